#include "clothloop/core/files.h"

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "clothloop/core/errors.h"

namespace clothloop {
namespace fs = std::filesystem;

fs::path temporary_beside(const fs::path& path) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  // The process id keeps parallel writers (benchmark workers) apart; the extension is kept
  // so libraries that pick a format from the name (OpenCV) still see it.
  // (Built by appending: GCC 12 warns falsely (-Wrestrict) about "." + std::string.)
  std::string name = ".";
  name += path.stem().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  name += path.extension().string();
  fs::path temporary = path;
  temporary.replace_filename(name);
  return temporary;
}

void commit_temporary(const fs::path& temporary, const fs::path& path) {
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) {
    fs::remove(temporary, error);
    throw std::runtime_error("cannot move " + temporary.string() + " to " + path.string());
  }
}

void write_file_atomically(const fs::path& path, std::string_view bytes) {
  const fs::path temporary = temporary_beside(path);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + temporary.string());
  }
  commit_temporary(temporary, path);
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace clothloop
