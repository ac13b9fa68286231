// The one exception type of the perception module (asset loading and API misuse).
#pragma once

#include <stdexcept>
#include <string>

namespace evb::perception {

/// Thrown when a model asset (.cao, .init) cannot be read or is malformed, or when the API is
/// misused; the message names the file and line or the argument and what was expected.
class PerceptionError : public std::runtime_error {
 public:
  explicit PerceptionError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace evb::perception
