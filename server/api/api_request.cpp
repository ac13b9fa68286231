// Strict parsing of the REST API's request bodies and its error JSON (see api.h). Kept apart from
// the JSON views so that it builds alone: the fuzz harness of the request parsers links this file
// without the simulator behind the views.
#include <algorithm>
#include <string>
#include <vector>

#include "server/api/api.h"

namespace evb::server {
namespace {

using nlohmann::json;

const char* typeName(const json& value) {
  switch (value.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

// Follows a parse to tell where it failed as a JSON pointer ("/points/1/u"): nlohmann's
// out_of_range for a number beyond a double's range says neither the field nor the byte.
class PathTracker : public json::json_sax_t {
 public:
  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    frames_.push_back(Frame{});
    return true;
  }
  bool key(string_t& key) override {
    frames_.back().key = key;
    return true;
  }
  bool end_object() override {
    frames_.pop_back();
    return value();
  }
  bool start_array(std::size_t) override {
    frames_.push_back(Frame{true, 0, ""});
    return true;
  }
  bool end_array() override {
    frames_.pop_back();
    return value();
  }
  bool parse_error(std::size_t, const std::string&, const json::exception&) override {
    failed_at_ = pointer();
    return false;
  }
  // "/" for the body itself, like the other errors about the whole body.
  const std::string& failedAt() const { return failed_at_; }

 private:
  struct Frame {
    bool array = false;
    std::size_t index = 0;  // arrays: the element being read
    std::string key;        // objects: the member being read
  };
  // A value ended: in an array, the next one has the next index.
  bool value() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    return true;
  }
  std::string pointer() const {
    std::string out;
    for (const Frame& frame : frames_) {
      out += '/';
      if (frame.array) {
        out += std::to_string(frame.index);
        continue;
      }
      for (char c : frame.key) {  // RFC 6901: "~" -> "~0", "/" -> "~1"
        if (c == '~') {
          out += "~0";
        } else if (c == '/') {
          out += "~1";
        } else {
          out += c;
        }
      }
    }
    return out.empty() ? "/" : out;
  }
  std::vector<Frame> frames_;
  std::string failed_at_ = "/";
};

}  // namespace

json errorJson(const std::string& code, const std::string& message, const std::string& where) {
  return json{{"error", {{"code", code}, {"message", message}, {"where", where}}}};
}

std::string dumpJson(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

json parseBodyObject(const std::string& body, const std::vector<std::string>& allowed,
                     bool empty_is_object) {
  if (body.empty() && empty_is_object) return json::object();
  json doc;
  try {
    doc = json::parse(body);
  } catch (const json::parse_error& error) {
    // nlohmann's byte position tells the client where the text broke. Its message quotes the
    // bytes read last, which may be invalid UTF-8: dumpJson() replaces those.
    throw ApiError(400, "bad_json", std::string("the body is not valid JSON: ") + error.what(),
                   "byte " + std::to_string(error.byte));
  } catch (const json::out_of_range&) {
    // A number too large for a double (1e400, 5,000 digits): valid JSON, but no value we can hold.
    // Parse again, only to find where it is (a failed body is rare and at most max_body_bytes).
    PathTracker tracker;
    json::sax_parse(body, &tracker);
    throw ApiError(422, "invalid_value",
                   "the number at " + tracker.failedAt() +
                       " is out of range (numbers must fit a 64-bit float, |x| < 1.8e308)",
                   tracker.failedAt());
  } catch (const json::exception& error) {
    throw ApiError(400, "bad_json", std::string("the body is not valid JSON: ") + error.what(),
                   "/");
  }
  if (!doc.is_object()) {
    throw ApiError(400, "wrong_type",
                   std::string("the body must be a JSON object, not ") + typeName(doc), "/");
  }
  for (const auto& [key, value] : doc.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string names;
      for (const std::string& name : allowed) names += (names.empty() ? "" : ", ") + name;
      throw ApiError(400, "unknown_field",
                     "unknown field '" + key + "' (expected one of: " + names + ")", "/" + key);
    }
  }
  return doc;
}

std::optional<std::string> stringField(const json& object, const std::string& key,
                                       const std::string& where_prefix) {
  auto found = object.find(key);
  if (found == object.end()) return std::nullopt;
  if (!found->is_string()) {
    throw ApiError(400, "wrong_type", "'" + key + "' must be a string, not " + typeName(*found),
                   where_prefix + "/" + key);
  }
  return found->get<std::string>();
}

std::optional<double> numberField(const json& object, const std::string& key,
                                  const std::string& where_prefix) {
  auto found = object.find(key);
  if (found == object.end()) return std::nullopt;
  if (!found->is_number()) {
    throw ApiError(400, "wrong_type", "'" + key + "' must be a number, not " + typeName(*found),
                   where_prefix + "/" + key);
  }
  const double value = found->get<double>();
  if (!std::isfinite(value)) {
    throw ApiError(422, "invalid_value", "'" + key + "' must be finite", where_prefix + "/" + key);
  }
  return value;
}

std::optional<std::uint64_t> unsignedField(const json& object, const std::string& key,
                                           const std::string& where_prefix) {
  auto found = object.find(key);
  if (found == object.end()) return std::nullopt;
  if (found->is_number_unsigned()) return found->get<std::uint64_t>();
  if (found->is_number_integer()) {
    throw ApiError(422, "invalid_value", "'" + key + "' must not be negative",
                   where_prefix + "/" + key);
  }
  // An integer literal beyond 64 bits is read as a double: an integer still, only too large.
  if (found->is_number_float()) {
    const double value = found->get<double>();
    if (value >= 18446744073709551616.0) {
      throw ApiError(422, "invalid_value",
                     "'" + key + "' must be at most 18446744073709551615 (2^64 - 1)",
                     where_prefix + "/" + key);
    }
    if (value <= -9223372036854775808.0) {
      throw ApiError(422, "invalid_value", "'" + key + "' must not be negative",
                     where_prefix + "/" + key);
    }
  }
  throw ApiError(400, "wrong_type",
                 "'" + key + "' must be a non-negative integer, not " +
                     (found->is_number_float() ? std::string("a fraction") : typeName(*found)),
                 where_prefix + "/" + key);
}

RunConfig parseRunConfig(const std::string& body, const std::vector<std::string>& scenarios,
                         const std::string& source_root) {
  const json doc = parseBodyObject(
      body, {"scenario", "seed", "operator", "realtime_factor", "operator_faults"}, false);
  RunConfig config;
  config.source_root = source_root;
  const std::optional<std::string> scenario = stringField(doc, "scenario");
  if (!scenario) throw ApiError(400, "missing_field", "'scenario' is required", "/scenario");
  // Over the network only the server's own scenarios may be named: a path would let a client make
  // the server read any file.
  if (std::find(scenarios.begin(), scenarios.end(), *scenario) == scenarios.end()) {
    std::string names;
    for (const std::string& name : scenarios) names += (names.empty() ? "" : ", ") + name;
    throw ApiError(422, "unknown_scenario",
                   "no scenario '" + *scenario + "' (available: " + names + ")", "/scenario");
  }
  config.scenario = *scenario;
  if (auto seed = unsignedField(doc, "seed")) config.seed = *seed;
  if (auto mode = stringField(doc, "operator")) {
    const std::optional<OperatorMode> parsed = mission::parseOperatorMode(*mode);
    if (!parsed) {
      throw ApiError(422, "invalid_value",
                     "'operator' must be one of " + std::string(mission::operatorModeWords()) +
                         " (or \"auto\" for \"sim\"), not \"" + *mode + "\"",
                     "/operator");
    }
    config.operator_mode = *parsed;
  }
  if (auto factor = numberField(doc, "realtime_factor")) {
    if (*factor < 0.0 || *factor > 100.0) {
      throw ApiError(422, "invalid_value",
                     "'realtime_factor' must be in [0, 100] (0 = as fast as possible)",
                     "/realtime_factor");
    }
    config.realtime_factor = *factor;
  }
  if (auto faults = numberField(doc, "operator_faults")) {
    if (*faults < 0.0 || *faults > 1.0) {
      throw ApiError(422, "invalid_value", "'operator_faults' must be a probability in [0, 1]",
                     "/operator_faults");
    }
    config.operator_fault_probability = *faults;
  }
  return config;
}

OperatorPoints parseOperatorPoints(const std::string& body, int image_width, int image_height,
                                   std::size_t expected_points) {
  const json doc = parseBodyObject(body, {"frame", "points"}, false);
  OperatorPoints result;
  const std::optional<std::uint64_t> frame = unsignedField(doc, "frame");
  if (!frame) throw ApiError(400, "missing_field", "'frame' is required", "/frame");
  result.frame_number = *frame;
  auto points = doc.find("points");
  if (points == doc.end()) throw ApiError(400, "missing_field", "'points' is required", "/points");
  if (!points->is_array()) {
    throw ApiError(400, "wrong_type",
                   std::string("'points' must be an array, not ") + typeName(*points), "/points");
  }
  for (std::size_t i = 0; i < points->size(); ++i) {
    const json& point = (*points)[i];
    const std::string where = "/points/" + std::to_string(i);
    if (!point.is_object()) {
      throw ApiError(
          400, "wrong_type",
          "each point must be an object {\"u\", \"v\"}, not " + std::string(typeName(point)),
          where);
    }
    for (const auto& [key, value] : point.items()) {
      if (key != "u" && key != "v") {
        throw ApiError(400, "unknown_field", "unknown field '" + key + "' (expected u, v)",
                       where + "/" + key);
      }
    }
    const std::optional<double> u = numberField(point, "u", where);
    const std::optional<double> v = numberField(point, "v", where);
    if (!u) throw ApiError(400, "missing_field", "'u' is required", where + "/u");
    if (!v) throw ApiError(400, "missing_field", "'v' is required", where + "/v");
    if (*u < 0.0 || *u >= image_width) {
      throw ApiError(422, "out_of_image",
                     "u = " + std::to_string(*u) + " is outside the image (0 <= u < " +
                         std::to_string(image_width) + ")",
                     where + "/u");
    }
    if (*v < 0.0 || *v >= image_height) {
      throw ApiError(422, "out_of_image",
                     "v = " + std::to_string(*v) + " is outside the image (0 <= v < " +
                         std::to_string(image_height) + ")",
                     where + "/v");
    }
    result.points.push_back(ImagePoint{*u, *v});
  }
  if (expected_points != kAnyPointCount && result.points.size() != expected_points) {
    throw ApiError(422, "wrong_point_count",
                   "the request asks for " + std::to_string(expected_points) + " points, got " +
                       std::to_string(result.points.size()),
                   "/points");
  }
  return result;
}

}  // namespace evb::server
