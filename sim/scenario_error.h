// The one exception type of the sim module: a problem in a scenario, part catalogue or robot file.
#pragma once

#include <stdexcept>
#include <string>

namespace evb::sim {

/// Thrown when a sim asset (scenario JSON, part catalogue, robot JSON or URDF) is missing or
/// invalid. what() reads "<file>: <where>: <what was expected>"; where() is the JSON path
/// ("/parts/3/pose").
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, std::string where, const std::string& message)
      : std::runtime_error(file + ": " + (where.empty() ? std::string("/") : where) + ": " +
                           message),
        file_(std::move(file)),
        where_(std::move(where)) {}

  const std::string& file() const { return file_; }
  /// JSON path (RFC 6901 style, "/bins/2/class") or URDF element; "" for the whole file.
  const std::string& where() const { return where_; }

 private:
  std::string file_;
  std::string where_;
};

}  // namespace evb::sim
