// Errors shared by every module.
#pragma once

#include <stdexcept>
#include <string>

namespace clothloop {

/// Bad input from the user: a malformed file, an unknown key, an out-of-range value.
/// The message names the file and the line, key or field. The program exits with code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// A simulation that became unphysical (non-finite positions, extreme strain). Exit code 1.
class SimulationError : public std::runtime_error {
 public:
  explicit SimulationError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace clothloop
