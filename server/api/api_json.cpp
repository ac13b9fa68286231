// The JSON views the REST API answers with (see api.h); request parsing is in api_request.cpp.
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

// Millimetre (or milliradian) resolution keeps the state small and readable.
double round3(double value) { return std::round(value * 1000.0) / 1000.0; }
}  // namespace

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
                         {"size_y_m", round3(o.size_y_m)},
                         {"size_z_m", round3(o.size_z_m)}});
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
  // The 3D view poses the URDF with these (by joint name) on the base at base_truth.
  json joints = json::object();
  for (const auto& [name, position_rad] : s.arm_joints) {
    joints[name] = std::round(position_rad * 1e4) / 1e4;
  }
  state["arm_joints"] = joints;
  json arm_path = json::array();
  for (const Eigen::Vector3d& p : s.arm_path_B) {
    arm_path.push_back({round3(p.x()), round3(p.y()), round3(p.z())});
  }
  state["arm_path_B"] = arm_path;
  state["operator_waiting"] = s.operator_waiting;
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
                     {"path", node.path},
                     {"status", node.status},
                     {"time_s", round3(node.time_running_s)},
                     {"failures", node.failures},
                     {"subtree_failures", subtree_failures[i]},
                     {"current", node.status == "RUNNING" && !has_running_child[i]},
                     {"breakpoint", node.breakpoint}});
  }
  json out{{"status", toString(s.status)},
           {"sim_time_s", round3(s.sim_time_s)},
           {"current_node", s.current_node},
           {"version", s.tree_version},
           {"version_pending", s.tree_version_pending ? json(*s.tree_version_pending) : json()},
           {"breakpoint_hit", s.breakpoint_hit ? breakpointHitJson(*s.breakpoint_hit) : json()},
           {"nodes", nodes}};
  return out;
}

json breakpointNodeJson(const BreakpointNode& node) {
  return json{{"uid", node.uid}, {"path", node.path}, {"name", node.name}, {"type", node.type}};
}

json breakpointHitJson(const BreakpointHit& hit) {
  json out = breakpointNodeJson(hit.node);
  out["sim_time_s"] = round3(hit.sim_time_s);
  out["step"] = hit.by_step;
  return out;
}

json nodeDetailsJson(const NodeDetails& details) {
  json ports = json::array();
  for (const NodePort& port : details.ports) {
    ports.push_back({{"name", port.name},
                     {"direction", port.direction},
                     {"written", port.written},
                     {"key", port.key},
                     {"value", port.value}});
  }
  json blackboard = json::object();
  for (const auto& [key, value] : details.blackboard) blackboard[key] = value;
  json out = breakpointNodeJson(details.node);
  out["status"] = details.status;
  out["breakpoint"] = details.breakpoint;
  out["ports"] = ports;
  out["blackboard"] = blackboard;
  return out;
}

json operatorRequestJson(const OperatorRequest& request, const std::string& run_path) {
  json out{
      {"pending", true},
      {"request_id", request.request_id},
      {"frame", request.frame_number},
      {"class", std::string(sim::toString(request.part_class))},
      {"labels", request.point_labels},
      {"picture_url", run_path + "/operator/picture.png"},
      {"proposed", request.proposed},
      {"awaiting_acceptance", request.awaiting_acceptance},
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
