// Private helper of sim's loaders: reads nlohmann::json values while tracking the JSON path, so
// every error names the file and the path ("/parts/3/pose/x") and says what was expected.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/scenario_error.h"
#include "sim/types.h"

namespace evb::sim::detail {

/// The largest asset file (scenario, catalogue, robot JSON, URDF, behaviour tree) the loaders open.
inline constexpr std::uintmax_t kMaxAssetFileBytes = std::uintmax_t{16} << 20;  // 16 MiB

/// Why `path` cannot be read as an asset file ("file not found: ...", "not a regular file: ...",
/// "file too large: ..."), or "" if it names a regular file of at most `max_bytes`. Never throws.
std::string assetFileProblem(const std::filesystem::path& path,
                             std::uintmax_t max_bytes = kMaxAssetFileBytes);

/// A number for messages: "0.5", "1e+308" (not std::to_string's fixed six decimals).
std::string numberText(double v);

/// A JSON value plus where it is; cheap to copy (holds a pointer into the document).
class JsonNode {
 public:
  JsonNode(const nlohmann::json& value, std::string file, std::string path)
      : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

  /// Parses a whole file; throws ScenarioError for a missing file, a directory or device, a file
  /// larger than kMaxAssetFileBytes, a syntax error or a number beyond a double's range (the last
  /// two name the JSON path the parser had reached, e.g. "/tray/floor_top_z_m").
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

  double number() const;       // finite
  double positive() const;     // > 0
  double nonNegative() const;  // >= 0
  // Bounded reads (the loaders' sane maxima): fail with the bounds and the value read.
  double numberIn(double lo, double hi) const;  // finite, in [lo, hi]
  double positiveAtMost(double max) const;      // in (0, max]
  int integer() const;                          // an integer that fits an int
  int integerIn(int lo, int hi) const;          // an integer in [lo, hi]
  bool boolean() const;
  std::string string() const;
  Eigen::Vector2d vec2() const;
  Eigen::Vector3d vec3() const;
  Eigen::Vector2d vec2In(double lo, double hi) const;  // each component in [lo, hi]
  Eigen::Vector3d vec3In(double lo, double hi) const;
  /// Sizes: each component in (0, max]; an error names the component ("/size_m/1").
  Eigen::Vector2d sizes2(double max) const;
  Eigen::Vector3d sizes3(double max) const;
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
