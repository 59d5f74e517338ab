// fmp::Error: the one exception type for misuse, bad input and I/O failure.
#pragma once

#include <stdexcept>
#include <string>

namespace fmp {

/// Thrown for misuse, bad input and I/O failure. The message names the file, the field (or
/// element) and the offending value, e.g. "robots/x.urdf: joint 'elbow': unknown type 'hinge'".
/// Expected outcomes (no path found, IK infeasible, ...) are never reported with it.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace fmp
