// Small file helpers: every output is written atomically so an interrupted run never
// leaves a half-written file behind (write to a temporary beside it, then rename).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace clothloop {

/// Writes `bytes` to `path` atomically (temporary file in the same folder + rename).
/// Creates missing parent folders. Throws std::runtime_error on I/O failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

/// Reads a whole file. Throws InputError naming the file if it cannot be read.
std::string read_file(const std::filesystem::path& path);

/// A temporary path beside `path` for atomic writes by libraries that write files themselves
/// (OpenCV, gnuplot): write there, then call commit_temporary().
std::filesystem::path temporary_beside(const std::filesystem::path& path);
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& path);

}  // namespace clothloop
