// Path-tracking JSON reading for the scenario, catalogue and robot loaders.
#include "sim/detail/json_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>

namespace evb::sim::detail {

namespace {
std::string typeName(const nlohmann::json& v) { return v.type_name(); }

// Builds the document like nlohmann::json::parse while tracking the JSON path of the value being
// read, so that a syntax error or a number beyond a double's range (nlohmann's out_of_range.406
// for 1e400) names where it is.
class PathTrackingSax {
 public:
  using Json = nlohmann::json;
  PathTrackingSax(Json& root, std::string file) : dom_(root, true), file_(std::move(file)) {}

  bool null() { return value(dom_.null()); }
  bool boolean(bool v) { return value(dom_.boolean(v)); }
  bool number_integer(Json::number_integer_t v) { return value(dom_.number_integer(v)); }
  bool number_unsigned(Json::number_unsigned_t v) { return value(dom_.number_unsigned(v)); }
  bool number_float(Json::number_float_t v, const Json::string_t& s) {
    return value(dom_.number_float(v, s));
  }
  bool string(Json::string_t& v) { return value(dom_.string(v)); }
  bool binary(Json::binary_t& v) { return value(dom_.binary(v)); }
  bool start_object(std::size_t n) {
    stack_.push_back({false, 0, {}, false});
    return dom_.start_object(n);
  }
  bool key(Json::string_t& k) {
    stack_.back().key = k;
    stack_.back().has_key = true;
    return dom_.key(k);
  }
  bool end_object() {
    stack_.pop_back();
    return value(dom_.end_object());
  }
  bool start_array(std::size_t n) {
    stack_.push_back({true, 0, {}, false});
    return dom_.start_array(n);
  }
  bool end_array() {
    stack_.pop_back();
    return value(dom_.end_array());
  }
  template <class Exception>
  bool parse_error(std::size_t /*position*/, const std::string& token, const Exception& e) {
    if constexpr (std::is_same_v<Exception, nlohmann::json::out_of_range>) {
      throw ScenarioError(file_, path(),
                          "number out of range: " + token + " (a double holds at most 1.8e308)");
    } else {
      throw ScenarioError(file_, path(), std::string("invalid JSON: ") + e.what());
    }
  }

 private:
  struct Level {
    bool array;
    std::size_t index;
    std::string key;
    bool has_key;
  };
  // A value (scalar or closed container) is complete: the enclosing array moves to its next index.
  bool value(bool ok) {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
    return ok;
  }
  std::string path() const {
    std::string out;
    for (const Level& l : stack_) {
      if (l.array) {
        out += "/" + std::to_string(l.index);
      } else if (l.has_key) {
        out += "/" + l.key;
      }
    }
    return out;
  }

  nlohmann::detail::json_sax_dom_parser<Json> dom_;
  std::string file_;
  std::vector<Level> stack_;
};
}  // namespace

std::string assetFileProblem(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::file_status st = fs::status(path, ec);  // follows symlinks
  if (st.type() == fs::file_type::not_found) return "file not found: " + path.string();
  if (ec) return "cannot read " + path.string() + ": " + ec.message();
  if (st.type() != fs::file_type::regular) {
    std::string kind =
        st.type() == fs::file_type::directory ? "a directory" : "a device or special file";
    return "not a regular file: " + path.string() + " is " + kind;
  }
  std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec) return "cannot read " + path.string() + ": " + ec.message();
  if (bytes > max_bytes) {
    return "file too large: " + path.string() + " has " + std::to_string(bytes) +
           " bytes (at most " + std::to_string(max_bytes) + ")";
  }
  return "";
}

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

nlohmann::json JsonNode::parseFile(const std::string& file) {
  if (std::string problem = assetFileProblem(file); !problem.empty()) {
    throw ScenarioError(file, "", problem);
  }
  std::ifstream in(file);
  if (!in) throw ScenarioError(file, "", "cannot open the file");
  nlohmann::json doc;
  PathTrackingSax sax(doc, file);
  try {
    nlohmann::json::sax_parse(in, &sax, nlohmann::json::input_format_t::json, true, false);
  } catch (const std::ios_base::failure& e) {
    throw ScenarioError(file, "", std::string("cannot read the file: ") + e.what());
  }
  return doc;
}

void JsonNode::fail(const std::string& message) const {
  throw ScenarioError(file_, path_, message);
}

bool JsonNode::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonNode JsonNode::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected an object, got " + typeName(*value_));
  auto it = value_->find(key);
  if (it == value_->end()) fail("missing field \"" + key + "\"");
  return JsonNode(*it, file_, path_ + "/" + key);
}

JsonNode JsonNode::at(std::size_t index) const {
  if (!value_->is_array()) fail("expected an array, got " + typeName(*value_));
  if (index >= value_->size()) fail("index " + std::to_string(index) + " out of range");
  return JsonNode((*value_)[index], file_, path_ + "/" + std::to_string(index));
}

std::size_t JsonNode::size() const {
  if (!value_->is_array()) fail("expected an array, got " + typeName(*value_));
  return value_->size();
}

void JsonNode::allowOnly(std::initializer_list<const char*> allowed) const {
  if (!value_->is_object()) fail("expected an object, got " + typeName(*value_));
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    const std::string& key = it.key();
    if (key.rfind("comment", 0) == 0) continue;
    bool ok = std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; });
    if (!ok) {
      std::ostringstream expected;
      for (const char* a : allowed) expected << (expected.tellp() > 0 ? ", " : "") << a;
      throw ScenarioError(
          file_, path_ + "/" + key,
          "unknown field \"" + key + "\" (expected one of: " + expected.str() + ")");
    }
  }
}

std::vector<std::string> JsonNode::keys() const {
  if (!value_->is_object()) fail("expected an object, got " + typeName(*value_));
  std::vector<std::string> out;
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    if (it.key().rfind("comment", 0) == 0) continue;
    out.push_back(it.key());
  }
  return out;
}

double JsonNode::number() const {
  if (!value_->is_number()) fail("expected a number, got " + typeName(*value_));
  double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

double JsonNode::positive() const {
  double v = number();
  if (!(v > 0.0)) fail("expected a positive number, got " + numberText(v));
  return v;
}

double JsonNode::nonNegative() const {
  double v = number();
  if (v < 0.0) fail("expected a non-negative number, got " + numberText(v));
  return v;
}

double JsonNode::numberIn(double lo, double hi) const {
  double v = number();
  if (v < lo || v > hi) {
    fail("expected a number in [" + numberText(lo) + ", " + numberText(hi) + "], got " +
         numberText(v));
  }
  return v;
}

double JsonNode::positiveAtMost(double max) const {
  double v = number();
  if (!(v > 0.0) || v > max) {
    fail("expected a positive number of at most " + numberText(max) + ", got " + numberText(v));
  }
  return v;
}

int JsonNode::integer() const {
  return integerIn(std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
}

int JsonNode::integerIn(int lo, int hi) const {
  if (!value_->is_number_integer()) fail("expected an integer, got " + typeName(*value_));
  // Compare before narrowing: get<int>() would wrap 2^63 or 2^32 + 1 silently.
  bool in_range = false;
  if (value_->is_number_unsigned()) {  // nlohmann parses every non-negative integer as unsigned
    std::uint64_t u = value_->get<std::uint64_t>();
    in_range = hi >= 0 && u <= static_cast<std::uint64_t>(hi) && static_cast<std::int64_t>(u) >= lo;
  } else {
    std::int64_t v = value_->get<std::int64_t>();
    in_range = v >= lo && v <= hi;
  }
  if (!in_range) {
    fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
         value_->dump());
  }
  return static_cast<int>(value_->get<std::int64_t>());
}

bool JsonNode::boolean() const {
  if (!value_->is_boolean()) fail("expected true or false, got " + typeName(*value_));
  return value_->get<bool>();
}

std::string JsonNode::string() const {
  if (!value_->is_string()) fail("expected a string, got " + typeName(*value_));
  return value_->get<std::string>();
}

std::vector<double> JsonNode::numbers() const {
  std::vector<double> out(size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = at(i).number();
  return out;
}

Eigen::Vector2d JsonNode::vec2() const {
  if (size() != 2) fail("expected an array of 2 numbers");
  return {at(std::size_t{0}).number(), at(std::size_t{1}).number()};
}

Eigen::Vector3d JsonNode::vec3() const {
  if (size() != 3) fail("expected an array of 3 numbers");
  return {at(std::size_t{0}).number(), at(std::size_t{1}).number(), at(std::size_t{2}).number()};
}

Eigen::Vector2d JsonNode::vec2In(double lo, double hi) const {
  if (size() != 2) fail("expected an array of 2 numbers");
  return {at(std::size_t{0}).numberIn(lo, hi), at(std::size_t{1}).numberIn(lo, hi)};
}

Eigen::Vector3d JsonNode::vec3In(double lo, double hi) const {
  if (size() != 3) fail("expected an array of 3 numbers");
  return {at(std::size_t{0}).numberIn(lo, hi), at(std::size_t{1}).numberIn(lo, hi),
          at(std::size_t{2}).numberIn(lo, hi)};
}

Eigen::Vector2d JsonNode::sizes2(double max) const {
  if (size() != 2) fail("expected an array of 2 sizes");
  return {at(std::size_t{0}).positiveAtMost(max), at(std::size_t{1}).positiveAtMost(max)};
}

Eigen::Vector3d JsonNode::sizes3(double max) const {
  if (size() != 3) fail("expected an array of 3 sizes");
  return {at(std::size_t{0}).positiveAtMost(max), at(std::size_t{1}).positiveAtMost(max),
          at(std::size_t{2}).positiveAtMost(max)};
}

Rgb JsonNode::color() const {
  Eigen::Vector3d c = vec3();
  if (c.minCoeff() < 0.0 || c.maxCoeff() > 1.0) fail("expected colour components in [0, 1]");
  return Rgb{static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())};
}

Pose2 JsonNode::pose2() const {
  allowOnly({"x", "y", "yaw_deg"});
  return Pose2{number("x"), number("y"), number("yaw_deg") * M_PI / 180.0};
}

PartClass JsonNode::partClass() const {
  std::string name = string();
  auto c = partClassFromString(name);
  if (!c) {
    fail("unknown part class \"" + name +
         "\" (expected cover_plate_a, cover_plate_b, battery_module or l_bracket)");
  }
  return *c;
}

}  // namespace evb::sim::detail
