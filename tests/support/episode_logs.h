// Comparing episode logs across runs in tests.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "support/temp_dir.h"

namespace clothloop::testing {

/// An episode log (JSON lines) without its wall times, the only thing a rerun may change.
inline std::string without_wall_times(const std::filesystem::path& log) {
  std::string kept;
  std::istringstream in(read_bytes(log));
  for (std::string line; std::getline(in, line);) {
    nlohmann::json record = nlohmann::json::parse(line);
    record.erase("wall_s");
    kept += record.dump() + "\n";
  }
  return kept;
}

}  // namespace clothloop::testing
