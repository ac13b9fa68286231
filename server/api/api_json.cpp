// Strict request parsing and the JSON views the REST API answers with (see api.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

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

// Millimetre (or milliradian) resolution keeps the state small and readable.
double round3(double value) { return std::round(value * 1000.0) / 1000.0; }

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
    if (*mode == "web") {
      config.operator_mode = OperatorMode::kWeb;
    } else if (*mode == "auto") {
      config.operator_mode = OperatorMode::kAuto;
    } else {
      throw ApiError(422, "invalid_value",
                     "'operator' must be \"web\" or \"auto\", not \"" + *mode + "\"", "/operator");
    }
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

json listScenarios(const std::string& source_root) {
  namespace fs = std::filesystem;
  json list = json::array();
  const fs::path folder = fs::path(source_root) / "assets" / "scenarios";
  std::error_code error;
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, error)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    json item{{"name", file.stem().string()}, {"description", ""}};
    std::ifstream in(file);
    const json doc = json::parse(in, nullptr, false);
    if (doc.is_object()) {
      if (doc.contains("description") && doc["description"].is_string()) {
        item["description"] = doc["description"];
      }
      if (doc.contains("parts") && doc["parts"].is_array()) item["parts"] = doc["parts"].size();
    } else {
      item["error"] = "not valid JSON";
    }
    list.push_back(item);
  }
  return list;
}

std::vector<std::string> scenarioNames(const std::string& source_root) {
  std::vector<std::string> names;
  for (const json& item : listScenarios(source_root)) names.push_back(item["name"]);
  return names;
}

json poseJson(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.rotation());
  const Eigen::Vector3d p = X.translation();
  return json{{"p", {round3(p.x()), round3(p.y()), round3(p.z())}},
              {"q", {q.w(), q.x(), q.y(), q.z()}}};
}

json pose2Json(const sim::Pose2& pose) {
  return json{{"x", round3(pose.x)}, {"y", round3(pose.y)}, {"yaw", round3(pose.yaw)}};
}

json stateJson(const RunSnapshot& s) {
  json state;
  state["status"] = toString(s.status);
  state["sim_time_s"] = round3(s.sim_time_s);
  state["wall_time_s"] = round3(s.wall_time_s);
  state["operator_time_s"] = round3(s.operator_time_s);
  state["realtime_factor"] = round3(s.realtime_factor_measured);
  state["parts_placed"] = s.parts_placed;
  state["parts_total"] = s.parts_total;
  state["current_node"] = s.current_node;
  state["base_estimate"] = pose2Json(s.base_estimate);
  state["base_truth"] = pose2Json(s.base_truth);
  json path = json::array();
  for (const sim::Pose2& pose : s.global_path) {
    path.push_back({round3(pose.x), round3(pose.y), round3(pose.yaw)});
  }
  state["global_path"] = path;
  json band = json::array();
  for (const auto& [pose, radius] : s.elastic_band) {
    band.push_back({{"x", round3(pose.x)}, {"y", round3(pose.y)}, {"r", round3(radius)}});
  }
  state["elastic_band"] = band;
  json points = json::array();
  for (const Eigen::Vector2d& p : s.laser_points_W)
    points.push_back({round3(p.x()), round3(p.y())});
  state["laser_points"] = points;
  json obstacles = json::array();
  for (const RunSnapshot::Obstacle& o : s.obstacles) {
    obstacles.push_back({{"name", o.name},
                         {"shape", o.shape},
                         {"pose", pose2Json(o.pose)},
                         {"size_x_m", round3(o.size_x_m)},
                         {"size_y_m", round3(o.size_y_m)}});
  }
  state["obstacles"] = obstacles;
  json parts = json::array();
  for (const RunSnapshot::Part& part : s.parts) {
    json item = poseJson(part.X_WO);
    item["id"] = part.id;
    item["class"] = part.part_class;
    item["where"] = part.where;
    const Eigen::Vector3d x_axis = part.X_WO.rotation().col(0);
    item["yaw"] = round3(std::atan2(x_axis.y(), x_axis.x()));
    parts.push_back(item);
  }
  state["parts"] = parts;
  state["held_part"] = s.held_part ? json(*s.held_part) : json(nullptr);
  state["failure"] = s.failure ? json(*s.failure) : json(nullptr);
  return state;
}

// The frame's true camera pose is ground truth: the page shows it beside the estimate, and tests
// check the operator's clicks against it.
json cameraJson(const CameraImage& image) {
  const sim::CameraIntrinsics& k = image.intrinsics;
  return json{{"frame", image.frame_number},
              {"time_s", image.time_s},
              {"X_WC", poseJson(image.X_WC_true)},
              {"intrinsics",
               {{"width", k.width},
                {"height", k.height},
                {"fx", k.fx},
                {"fy", k.fy},
                {"cx", k.cx},
                {"cy", k.cy}}}};
}

json treeJson(const RunSnapshot& s) {
  // Subtree figures: failures summed over descendants; a node is "current" when it runs and none
  // of its children does (the deepest running nodes).
  std::map<int, std::size_t> index;
  for (std::size_t i = 0; i < s.tree.size(); ++i) index[s.tree[i].uid] = i;
  std::vector<int> subtree_failures(s.tree.size(), 0);
  std::vector<bool> has_running_child(s.tree.size(), false);
  for (std::size_t i = 0; i < s.tree.size(); ++i) {
    const TreeNodeView& node = s.tree[i];
    if (node.status == "RUNNING" && index.contains(node.parent_uid)) {
      has_running_child[index[node.parent_uid]] = true;
    }
    // Walk up the ancestors (trees are shallow; a guard stops a malformed cycle).
    int uid = node.uid;
    for (int depth = 0; depth < 256 && index.contains(uid); ++depth) {
      const std::size_t at = index[uid];
      subtree_failures[at] += node.failures;
      uid = s.tree[at].parent_uid;
    }
  }
  json nodes = json::array();
  for (std::size_t i = 0; i < s.tree.size(); ++i) {
    const TreeNodeView& node = s.tree[i];
    nodes.push_back({{"uid", node.uid},
                     {"parent", node.parent_uid},
                     {"name", node.name},
                     {"type", node.type},
                     {"status", node.status},
                     {"time_s", round3(node.time_running_s)},
                     {"failures", node.failures},
                     {"subtree_failures", subtree_failures[i]},
                     {"current", node.status == "RUNNING" && !has_running_child[i]}});
  }
  return json{{"status", toString(s.status)},
              {"sim_time_s", round3(s.sim_time_s)},
              {"current_node", s.current_node},
              {"nodes", nodes}};
}

json operatorRequestJson(const OperatorRequest& request, const std::string& run_path) {
  json out{
      {"pending", true},
      {"request_id", request.request_id},
      {"frame", request.frame_number},
      {"class", std::string(sim::toString(request.part_class))},
      {"labels", request.point_labels},
      {"picture_url", run_path + "/operator/picture.png"},
      {"last_rejection", request.last_rejection ? json(*request.last_rejection) : json(nullptr)}};
  return out;
}

json trackingOutcomeJson(const TrackingOutcome& outcome, const std::string& run_path) {
  return json{{"accepted", outcome.accepted},
              {"rejection_reason", outcome.rejection_reason},
              {"X_CO", poseJson(outcome.X_CO)},
              {"X_WO", poseJson(outcome.X_WO)},
              {"projection_error_deg", outcome.projection_error_deg},
              {"valid_edge_share", outcome.valid_edge_share},
              {"overlay_url", run_path + "/operator/overlay.png"}};
}

json storedRunJson(const StoredRun& run) {
  return json{{"id", run.id},
              {"scenario", run.record.scenario},
              {"seeds", run.record.seeds},
              {"seed", run.record.seeds.empty() ? json(nullptr) : json(run.record.seeds.front())},
              {"operator", run.record.operator_mode},
              {"realtime_factor", run.record.realtime_factor},
              {"operator_faults", run.record.operator_fault_probability},
              {"source", run.record.source},
              {"status", run.status},
              {"created_at", run.created_at},
              {"finished_at", run.finished_at},
              {"sim_time_s", round3(run.sim_time_s)},
              {"wall_time_s", round3(run.wall_time_s)},
              {"parts_placed", run.parts_placed},
              {"parts_total", run.parts_total},
              {"trials", run.trials},
              {"trials_placed", run.trials_placed},
              {"trials_total", run.trials_total},
              {"trials_sim_time_s_mean", round3(run.trials_sim_time_s_mean)},
              {"failure", run.failure.empty() ? json(nullptr) : json(run.failure)}};
}

}  // namespace evb::server
