// Private helper of sim's loaders: reads nlohmann::json values while tracking the JSON path, so
// every error names the file and the path ("/parts/3/pose/x") and says what was expected.
#pragma once

#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/scenario_error.h"
#include "sim/types.h"

namespace evb::sim::detail {

/// A JSON value plus where it is; cheap to copy (holds a pointer into the document).
class JsonNode {
 public:
  JsonNode(const nlohmann::json& value, std::string file, std::string path)
      : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

  /// Parses a whole file; throws ScenarioError for a missing file or a syntax error.
  static nlohmann::json parseFile(const std::string& file);

  const nlohmann::json& value() const { return *value_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const std::string& message) const;

  bool isObject() const { return value_->is_object(); }
  bool has(const std::string& key) const;
  /// The member `key`; throws "missing field" if absent. The node must be an object.
  JsonNode at(const std::string& key) const;
  JsonNode at(std::size_t index) const;
  std::size_t size() const;  // array length; throws if not an array
  /// Throws if the object has a key not in `allowed` (keys starting with "comment" are allowed).
  void allowOnly(std::initializer_list<const char*> allowed) const;
  std::vector<std::string> keys() const;  // of an object, in document order (sorted by nlohmann)

  double number() const;
  double positive() const;     // > 0
  double nonNegative() const;  // >= 0
  int integer() const;
  bool boolean() const;
  std::string string() const;
  Eigen::Vector2d vec2() const;
  Eigen::Vector3d vec3() const;
  std::vector<double> numbers() const;
  Rgb color() const;
  /// {"x": m, "y": m, "yaw_deg": deg}
  Pose2 pose2() const;
  PartClass partClass() const;

  // Shorthands for members.
  double number(const std::string& key) const { return at(key).number(); }
  double number(const std::string& key, double fallback) const {
    return has(key) ? at(key).number() : fallback;
  }
  double positive(const std::string& key) const { return at(key).positive(); }
  double positive(const std::string& key, double fallback) const {
    return has(key) ? at(key).positive() : fallback;
  }
  std::string string(const std::string& key) const { return at(key).string(); }

 private:
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

}  // namespace evb::sim::detail
