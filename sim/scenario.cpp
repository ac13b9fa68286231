// Loads and validates a scenario file (see docs/scenario.md) and derives its static scene.
#include "sim/scenario.h"

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "sim/detail/geometry2d.h"
#include "sim/detail/json_reader.h"
#include "sim/robot_model.h"

namespace evb::sim {

using detail::JsonNode;
using detail::Rect2;

namespace {

// Sane maxima (docs/scenario.md, "Limits"): what one mobile manipulator can serve, and what keeps
// the occupancy map and the planners' grids (5 cm cells, over the workspace) small.
constexpr double kMaxCoordinate_m = 50.0;     // |x|, |y|, |z| of workspace corners and box centres
constexpr double kMaxWorkspaceSide_m = 50.0;  // the walled area, per axis
constexpr double kMaxWallHeight_m = 10.0;     // enclosing walls
constexpr double kMaxWallThickness_m = 1.0;
constexpr double kMaxTableSide_m = 10.0;    // tray and table, per axis
constexpr double kMaxTrayFloorTop_m = 1.5;  // the arm works top-down on the tray floor
constexpr double kMaxTrayWallHeight_m = 0.5;
constexpr double kMaxStaticBoxSide_m = kMaxWorkspaceSide_m;
constexpr double kMaxBinSide_m = 2.0;
constexpr int kMaxAttempts = 100;
constexpr double kMaxObstacleDistance_m = 100.0;  // ahead_*_m, lateral_max_m
constexpr double kMaxObstacleSide_m = 10.0;

Eigen::Isometry3d poseOnFloor(const Pose2& p, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.x, p.y, z);
  return X;
}

Shape boxShape(const Eigen::Vector3d& center, const Eigen::Vector3d& size, double yaw,
               const Rgb& color) {
  Shape s;
  s.kind = Shape::Kind::kBox;
  s.half_extents_m = 0.5 * size;
  s.X_BS = Eigen::Isometry3d::Identity();
  s.X_BS.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  s.X_BS.translation() = center;
  s.color = color;
  return s;
}

Rect2 baseFootprint(const Pose2& pose, const Eigen::Vector2d& footprint) {
  return Rect2{{pose.x, pose.y}, 0.5 * footprint, pose.yaw};
}

Rect2 binRect(const BinSpec& bin) {
  return Rect2{{bin.pose.x, bin.pose.y}, 0.5 * bin.size_m.head<2>(), bin.pose.yaw};
}

std::string poseText(const Pose2& p) {
  std::ostringstream s;
  s << "(" << p.x << ", " << p.y << ", " << p.yaw * 180.0 / M_PI << " deg)";
  return s.str();
}

NamedBasePose readNamedPose(const JsonNode& n, const std::string& id) {
  n.allowOnly({"pose", "side"});
  NamedBasePose out;
  out.id = id;
  out.pose = n.at("pose").pose2();
  out.side = n.has("side") ? n.string("side") : "";
  if (!out.side.empty() && out.side != "top" && out.side != "bottom") {
    n.at("side").fail("expected \"top\" or \"bottom\"");
  }
  return out;
}

// The camera's `lighting` object; absent fields keep the shipped workshop's values, and `lights`,
// when given, replaces the shipped lights.
Lighting readLighting(const JsonNode& n) {
  n.allowOnly({"shading", "exposure", "ambient", "lights"});
  Lighting out;
  if (n.has("shading")) {
    const std::string shading = n.string("shading");
    if (shading == "shaded") {
      out.shading = Shading::kShaded;
    } else if (shading == "flat") {
      out.shading = Shading::kFlat;
    } else {
      n.at("shading").fail("expected \"shaded\" or \"flat\", got \"" + shading + "\"");
    }
  }
  if (n.has("exposure")) out.exposure = n.at("exposure").positiveAtMost(kMaxExposure);
  if (n.has("ambient")) out.ambient = n.at("ambient").numberIn(0.0, kMaxAmbient);
  if (n.has("lights")) {
    const JsonNode lights = n.at("lights");
    if (lights.size() > static_cast<std::size_t>(kMaxLights)) {
      lights.fail("at most " + std::to_string(kMaxLights) + " lights, got " +
                  std::to_string(lights.size()));
    }
    out.lights.clear();
    int shadow_casters = 0;
    for (std::size_t i = 0; i < lights.size(); ++i) {
      const JsonNode l = lights.at(i);
      Light light;
      const std::string kind = l.string("kind");
      if (kind == "point") {
        l.allowOnly({"kind", "position_m", "intensity", "shadows"});
        light.kind = Light::Kind::kPoint;
        light.position_W = l.at("position_m").vec3In(-kMaxLightCoordinate_m, kMaxLightCoordinate_m);
      } else if (kind == "directional") {
        l.allowOnly({"kind", "direction", "intensity", "shadows"});
        light.kind = Light::Kind::kDirectional;
        light.direction_W = l.at("direction").vec3In(-kMaxLightCoordinate_m, kMaxLightCoordinate_m);
        if (light.direction_W.norm() < 1e-9) l.at("direction").fail("expected a non-zero vector");
      } else {
        l.at("kind").fail("expected \"point\" or \"directional\", got \"" + kind + "\"");
      }
      light.intensity = l.at("intensity").numberIn(0.0, kMaxLightIntensity);
      light.shadows = l.has("shadows") && l.at("shadows").boolean();
      if (light.shadows && ++shadow_casters > 1) {
        l.at("shadows").fail("only one light may cast shadows");
      }
      out.lights.push_back(light);
    }
  }
  return out;
}

}  // namespace

bool BinSpec::containsPoint(const Eigen::Vector3d& p_W, double margin_m) const {
  Eigen::Vector2d d(p_W.x() - pose.x, p_W.y() - pose.y);
  double lx = d.x() * std::cos(pose.yaw) + d.y() * std::sin(pose.yaw);
  double ly = -d.x() * std::sin(pose.yaw) + d.y() * std::cos(pose.yaw);
  Eigen::Vector2d inner = 0.5 * size_m.head<2>() - Eigen::Vector2d::Constant(wall_thickness_m);
  return std::abs(lx) <= inner.x() + margin_m && std::abs(ly) <= inner.y() + margin_m &&
         p_W.z() >= floor_thickness_m - margin_m && p_W.z() <= size_m.z() + margin_m;
}

const BinSpec* Scenario::binFor(PartClass part_class) const {
  for (const BinSpec& b : bins) {
    if (b.part_class == part_class) return &b;
  }
  return nullptr;
}

const BinSpec* Scenario::bin(const std::string& id) const {
  for (const BinSpec& b : bins) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

const PartSpec* Scenario::part(const std::string& id) const {
  for (const PartSpec& p : parts) {
    if (p.id == id) return &p;
  }
  return nullptr;
}

std::optional<Pose2> Scenario::basePose(const std::string& id) const {
  if (auto it = view_points.find(id); it != view_points.end()) return it->second.pose;
  if (auto it = candidate_base_poses.find(id); it != candidate_base_poses.end()) {
    return it->second.pose;
  }
  return std::nullopt;
}

std::string Scenario::baseFootprintProblem(const Pose2& pose,
                                           const Eigen::Vector2d& footprint_m) const {
  const Rect2 workspace{0.5 * (workspace_min_m + workspace_max_m),
                        0.5 * (workspace_max_m - workspace_min_m), 0.0};
  const Rect2 fp = baseFootprint(pose, footprint_m);
  for (const auto& c : fp.corners()) {
    if (!workspace.contains(c, -0.05)) return "the base footprint leaves the workspace";
  }
  std::vector<std::pair<std::string, Rect2>> obstacles;
  obstacles.emplace_back(
      "table", Rect2{tray.center_m, 0.5 * tray.table_size_m.cwiseMax(tray.outer_size_m), 0.0});
  for (const StaticBodySpec& body : static_bodies) {
    for (const StaticBox& box : body.boxes) {
      obstacles.emplace_back(
          body.name, Rect2{box.center_m.head<2>(), 0.5 * box.size_m.head<2>(), box.yaw_rad});
    }
  }
  for (const BinSpec& bin : bins) obstacles.emplace_back(bin.id, binRect(bin));
  for (const auto& [name, rect] : obstacles) {
    if (detail::rectSeparation(fp, rect) < 0.02)
      return "the base footprint is within 2 cm of " + name;
  }
  return "";
}

std::vector<Eigen::Vector2d> partFootprint(const PartClassSpec& spec, const Pose2& pose) {
  Eigen::Vector2d lo = spec.bbox_min_O_m.head<2>(), hi = spec.bbox_max_O_m.head<2>();
  Eigen::Vector2d c_O = 0.5 * (lo + hi);
  double cs = std::cos(pose.yaw), sn = std::sin(pose.yaw);
  Eigen::Vector2d c_W(pose.x + cs * c_O.x() - sn * c_O.y(), pose.y + sn * c_O.x() + cs * c_O.y());
  Rect2 r{c_W, 0.5 * (hi - lo), pose.yaw};
  auto c = r.corners();
  return {c.begin(), c.end()};
}

std::string scenarioPath(const std::string& name_or_path, const std::string& source_root) {
  namespace fs = std::filesystem;
  if (name_or_path.find('/') != std::string::npos ||
      (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".json")) {
    return name_or_path;
  }
  return (fs::path(source_root) / "assets" / "scenarios" / (name_or_path + ".json")).string();
}

Scenario loadScenario(const std::string& path, const std::string& assets_dir_in) {
  namespace fs = std::filesystem;
  nlohmann::json doc = JsonNode::parseFile(path);
  JsonNode root(doc, path, "");
  root.allowOnly({"name", "description", "robot", "catalog", "tree", "workspace", "tray",
                  "static_bodies", "bins", "parts", "view_points", "look_at_table_rad",
                  "candidate_base_poses", "collection_order", "start_pose", "obstacle_policy",
                  "lighting"});
  Scenario s;
  s.source_path = path;
  s.assets_dir = assets_dir_in.empty()
                     ? fs::absolute(fs::path(path)).parent_path().parent_path().string()
                     : assets_dir_in;
  s.name = root.string("name");
  s.description = root.has("description") ? root.string("description") : "";
  // A user's own layout (~/cell/my_layout.json) names its own tree beside it and the project's
  // robot and catalogue: a relative path is looked up beside the scenario file first, then in the
  // assets folder; an absolute path is taken as it is.
  const fs::path scenario_dir = fs::absolute(fs::path(path)).parent_path();
  auto resolve = [&](const std::string& key) {
    JsonNode n = root.at(key);
    const fs::path given = n.string();
    fs::path p = given.is_absolute() ? given : scenario_dir / given;
    std::error_code ec;
    if (!given.is_absolute() && !fs::exists(p, ec)) {
      p = fs::path(s.assets_dir) / given;
      if (!fs::exists(p, ec)) {
        n.fail("file not found: '" + given.string() + "' is neither beside the scenario (in " +
               scenario_dir.string() + ") nor in the assets folder (" + s.assets_dir + ")");
      }
    }
    // A directory, /dev/zero or a huge file would otherwise reach the readers (the behaviour tree
    // is read later, by the mission, which would read /dev/zero until memory runs out).
    if (std::string problem = detail::assetFileProblem(p); !problem.empty()) n.fail(problem);
    return p.string();
  };
  s.robot_file = resolve("robot");
  s.catalog_file = resolve("catalog");
  s.tree_file = resolve("tree");
  PartCatalog catalog = PartCatalog::load(s.catalog_file);
  RobotModel robot = RobotModel::load(s.robot_file);

  JsonNode ws = root.at("workspace");
  ws.allowOnly({"min_m", "max_m", "wall_height_m", "wall_thickness_m"});
  s.workspace_min_m = ws.at("min_m").vec2In(-kMaxCoordinate_m, kMaxCoordinate_m);
  s.workspace_max_m = ws.at("max_m").vec2In(-kMaxCoordinate_m, kMaxCoordinate_m);
  Eigen::Vector2d ws_size = s.workspace_max_m - s.workspace_min_m;
  if (ws_size.minCoeff() <= 1.0) {
    ws.fail("max_m must exceed min_m by more than 1 m on both axes");
  }
  if (ws_size.maxCoeff() > kMaxWorkspaceSide_m) {
    ws.fail("the workspace is " + detail::numberText(ws_size.x()) + " x " +
            detail::numberText(ws_size.y()) + " m; at most " +
            detail::numberText(kMaxWorkspaceSide_m) + " m a side");
  }
  s.wall_height_m = ws.at("wall_height_m").positiveAtMost(kMaxWallHeight_m);
  s.wall_thickness_m = ws.at("wall_thickness_m").positiveAtMost(kMaxWallThickness_m);
  Rect2 workspace{0.5 * (s.workspace_min_m + s.workspace_max_m),
                  0.5 * (s.workspace_max_m - s.workspace_min_m), 0.0};

  JsonNode tray = root.at("tray");
  tray.allowOnly({"center_m", "outer_size_m", "floor_top_z_m", "floor_thickness_m", "wall_height_m",
                  "wall_thickness_m", "table_size_m", "tray_color", "table_color"});
  s.tray.center_m = tray.at("center_m").vec2In(-kMaxCoordinate_m, kMaxCoordinate_m);
  s.tray.outer_size_m = tray.at("outer_size_m").sizes2(kMaxTableSide_m);
  s.tray.floor_top_z_m = tray.at("floor_top_z_m").positiveAtMost(kMaxTrayFloorTop_m);
  s.tray.floor_thickness_m = tray.positive("floor_thickness_m");
  s.tray.wall_height_m = tray.at("wall_height_m").positiveAtMost(kMaxTrayWallHeight_m);
  s.tray.wall_thickness_m = tray.positive("wall_thickness_m");
  s.tray.table_size_m = tray.at("table_size_m").sizes2(kMaxTableSide_m);
  s.tray.tray_color = tray.at("tray_color").color();
  s.tray.table_color = tray.at("table_color").color();
  if (s.tray.outer_size_m.minCoeff() <= 4 * s.tray.wall_thickness_m) {
    tray.at("outer_size_m").fail("tray too small for its walls");
  }
  if (s.tray.floor_thickness_m >= s.tray.floor_top_z_m) {
    tray.at("floor_thickness_m").fail("must be less than floor_top_z_m");
  }
  Rect2 table{s.tray.center_m, 0.5 * s.tray.table_size_m.cwiseMax(s.tray.outer_size_m), 0.0};
  for (const auto& c : table.corners()) {
    if (!workspace.contains(c)) tray.fail("the table does not fit inside the workspace");
  }

  // Static bodies.
  std::vector<std::pair<std::string, Rect2>> obstacles2d;  // footprints the base must avoid
  obstacles2d.emplace_back("table", table);
  if (root.has("static_bodies")) {
    JsonNode sb = root.at("static_bodies");
    for (std::size_t i = 0; i < sb.size(); ++i) {
      JsonNode b = sb.at(i);
      b.allowOnly({"name", "color", "boxes"});
      StaticBodySpec spec;
      spec.name = b.string("name");
      spec.color = b.at("color").color();
      JsonNode boxes = b.at("boxes");
      if (boxes.size() == 0) boxes.fail("expected at least one box");
      for (std::size_t k = 0; k < boxes.size(); ++k) {
        JsonNode bx = boxes.at(k);
        bx.allowOnly({"center_m", "size_m", "yaw_deg"});
        StaticBox box{bx.at("center_m").vec3In(-kMaxCoordinate_m, kMaxCoordinate_m),
                      bx.at("size_m").sizes3(kMaxStaticBoxSide_m),
                      bx.number("yaw_deg", 0.0) * M_PI / 180.0};
        spec.boxes.push_back(box);
        obstacles2d.emplace_back(
            spec.name, Rect2{box.center_m.head<2>(), 0.5 * box.size_m.head<2>(), box.yaw_rad});
      }
      s.static_bodies.push_back(spec);
    }
  }

  // Parts.
  JsonNode parts = root.at("parts");
  if (parts.size() == 0) parts.fail("expected at least one part");
  std::set<std::string> part_ids;
  Eigen::Vector2d inner_half = s.tray.innerHalfSize();
  Rect2 tray_inner{s.tray.center_m, inner_half, 0.0};
  std::vector<Rect2> part_rects;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    JsonNode p = parts.at(i);
    p.allowOnly({"id", "class", "pose"});
    PartSpec spec;
    spec.id = p.string("id");
    spec.part_class = p.at("class").partClass();
    spec.pose = p.at("pose").pose2();
    std::string prefix = std::string(toString(spec.part_class)) + "_";
    bool id_ok = spec.id.rfind(prefix, 0) == 0 && spec.id.size() > prefix.size() &&
                 spec.id.find_first_not_of("0123456789", prefix.size()) == std::string::npos &&
                 spec.id[prefix.size()] != '0';
    if (!id_ok)
      p.at("id").fail("expected \"" + prefix + "<n>\" with n >= 1, got \"" + spec.id + "\"");
    if (!part_ids.insert(spec.id).second) p.at("id").fail("duplicate part id \"" + spec.id + "\"");
    spec.X_WO = poseOnFloor(spec.pose, s.tray.floor_top_z_m);
    const PartClassSpec& cls = catalog.at(spec.part_class);
    auto corners = partFootprint(cls, spec.pose);
    for (const auto& c : corners) {
      if (!tray_inner.contains(c)) {
        p.at("pose").fail("part \"" + spec.id +
                          "\" reaches outside the tray's inner floor (corner " +
                          "at x=" + std::to_string(c.x()) + ", y=" + std::to_string(c.y()) + ")");
      }
    }
    Eigen::Vector2d lo = cls.bbox_min_O_m.head<2>(), hi = cls.bbox_max_O_m.head<2>();
    Eigen::Vector2d c_O = 0.5 * (lo + hi);
    Eigen::Vector2d c_W =
        Eigen::Rotation2Dd(spec.pose.yaw) * c_O + Eigen::Vector2d(spec.pose.x, spec.pose.y);
    Rect2 rect{c_W, 0.5 * (hi - lo), spec.pose.yaw};
    for (std::size_t k = 0; k < part_rects.size(); ++k) {
      if (detail::rectSeparation(rect, part_rects[k]) < 0.005) {
        p.at("pose").fail("part \"" + spec.id + "\" overlaps (or is within 5 mm of) part \"" +
                          s.parts[k].id + "\"");
      }
    }
    part_rects.push_back(rect);
    s.parts.push_back(spec);
  }

  // View points, the viewing configuration, candidate base poses and bins' place poses may be left
  // out: the robot then computes them from the workstation (planning/cell_poses.h). Given ones win.
  const bool has_views = root.has("view_points");
  const bool has_candidates = root.has("candidate_base_poses");
  if (has_views) {
    JsonNode vps = root.at("view_points");
    for (const std::string& id : vps.keys()) s.view_points[id] = readNamedPose(vps.at(id), id);
    if (s.view_points.empty()) vps.fail("expected at least one view point (or leave it out)");
  }
  if (has_candidates) {
    JsonNode cands = root.at("candidate_base_poses");
    for (const std::string& id : cands.keys()) {
      if (s.view_points.count(id)) cands.at(id).fail("id \"" + id + "\" is also a view point");
      s.candidate_base_poses[id] = readNamedPose(cands.at(id), id);
    }
    if (s.candidate_base_poses.empty()) {
      cands.fail("expected at least one candidate base pose (or leave it out)");
    }
  }

  // Bins (after the candidate poses: each names its place pose).
  JsonNode bins = root.at("bins");
  std::set<std::string> bin_ids;
  Eigen::Vector3d p_B_shoulder =
      robot.framePoseInBase("iiwa_link_2", robot.armHome()).translation();
  for (std::size_t i = 0; i < bins.size(); ++i) {
    JsonNode b = bins.at(i);
    b.allowOnly({"id", "class", "pose", "size_m", "wall_thickness_m", "floor_thickness_m",
                 "place_pose", "color"});
    BinSpec bin;
    bin.id = b.string("id");
    if (!bin_ids.insert(bin.id).second) b.at("id").fail("duplicate bin id \"" + bin.id + "\"");
    bin.part_class = b.at("class").partClass();
    if (s.binFor(bin.part_class)) {
      b.at("class").fail("a second bin for class " + std::string(toString(bin.part_class)));
    }
    bin.pose = b.at("pose").pose2();
    bin.size_m = b.at("size_m").sizes3(kMaxBinSide_m);
    bin.wall_thickness_m = b.positive("wall_thickness_m");
    if (2.0 * bin.wall_thickness_m >= bin.size_m.head<2>().minCoeff()) {
      b.at("wall_thickness_m")
          .fail("walls of " + detail::numberText(bin.wall_thickness_m) +
                " m leave no inside: they must be thinner than half the bin's " +
                detail::numberText(bin.size_m.x()) + " x " + detail::numberText(bin.size_m.y()) +
                " m footprint");
    }
    bin.floor_thickness_m = b.positive("floor_thickness_m");
    if (bin.floor_thickness_m >= bin.size_m.z()) {
      b.at("floor_thickness_m")
          .fail("must be less than the bin's height " + detail::numberText(bin.size_m.z()) + " m");
    }
    bin.color = b.at("color").color();
    bin.place_pose_id = b.has("place_pose") ? b.string("place_pose") : "";
    Rect2 rect = binRect(bin);
    for (const auto& c : rect.corners()) {
      if (!workspace.contains(c)) b.at("pose").fail("bin \"" + bin.id + "\" leaves the workspace");
    }
    for (const auto& [name, other] : obstacles2d) {
      if (detail::rectSeparation(rect, other) < 0.0) {
        b.at("pose").fail("bin \"" + bin.id + "\" overlaps " + name);
      }
    }
    if (!bin.place_pose_id.empty()) {
      auto place = s.candidate_base_poses.find(bin.place_pose_id);
      if (place == s.candidate_base_poses.end()) {
        b.at("place_pose").fail("no candidate base pose \"" + bin.place_pose_id + "\"");
      }
      // Reachable: the shoulder of the robot standing at the place pose within ~0.85 m of the bin
      // centre horizontally (the arm's top-down reach).
      const Pose2& pp = place->second.pose;
      Eigen::Vector2d shoulder =
          Eigen::Vector2d(pp.x, pp.y) + Eigen::Rotation2Dd(pp.yaw) * p_B_shoulder.head<2>();
      double reach = (shoulder - Eigen::Vector2d(bin.pose.x, bin.pose.y)).norm();
      if (reach > 0.85) {
        b.at("place_pose")
            .fail("bin \"" + bin.id + "\" is unreachable from its place pose: the shoulder is " +
                  std::to_string(reach) + " m from the bin centre (at most 0.85 m)");
      }
    }
    obstacles2d.emplace_back(bin.id, rect);
    s.bins.push_back(bin);
  }
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    if (!s.binFor(s.parts[i].part_class)) {
      bins.fail("no bin for class " + std::string(toString(s.parts[i].part_class)) + " (part \"" +
                s.parts[i].id + "\")");
    }
  }
  // Now that bins are obstacles too, check every named base pose's footprint.
  auto checkBasePose = [&](const JsonNode& where, const Pose2& pose, const std::string& what) {
    const std::string problem = s.baseFootprintProblem(pose, robot.footprint_m());
    if (!problem.empty()) where.fail(what + " " + poseText(pose) + ": " + problem);
  };
  for (const auto& [id, c] : s.candidate_base_poses) {
    checkBasePose(root.at("candidate_base_poses").at(id), c.pose, "candidate pose");
  }
  for (const auto& [id, vp] : s.view_points) {
    checkBasePose(root.at("view_points").at(id), vp.pose, "view point");
  }

  // Every part's grasp point must be within the arm's reach from some given candidate pose
  // (computed candidates are checked by planning's checkPartsReachable, with IK).
  for (std::size_t i = 0; has_candidates && i < s.parts.size(); ++i) {
    const PartSpec& part = s.parts[i];
    Eigen::Vector3d g = part.X_WO * catalog.at(part.part_class).grasp_face_center_m;
    double best = 1e9;
    for (const auto& [id, c] : s.candidate_base_poses) {
      Eigen::Vector2d shoulder = Eigen::Vector2d(c.pose.x, c.pose.y) +
                                 Eigen::Rotation2Dd(c.pose.yaw) * p_B_shoulder.head<2>();
      best = std::min(best, (shoulder - g.head<2>()).norm());
    }
    if (best > 0.80) {
      parts.at(i).at("pose").fail("part \"" + part.id + "\" is out of reach: its grasp point is " +
                                  std::to_string(best) +
                                  " m from the nearest candidate pose's shoulder (at most 0.80 m)");
    }
  }

  if (root.has("look_at_table_rad")) {
    JsonNode look = root.at("look_at_table_rad");
    s.look_at_table_rad = look.numbers();
    if (s.look_at_table_rad.size() != robot.armJoints().size()) {
      look.fail("expected " + std::to_string(robot.armJoints().size()) + " joint angles");
    }
    auto lower = robot.armLower(), upper = robot.armUpper();
    for (std::size_t j = 0; j < s.look_at_table_rad.size(); ++j) {
      if (s.look_at_table_rad[j] < lower[j] || s.look_at_table_rad[j] > upper[j]) {
        look.at(j).fail("outside the joint's limits [" + std::to_string(lower[j]) + ", " +
                        std::to_string(upper[j]) + "]");
      }
    }
  }

  JsonNode order = root.at("collection_order");
  std::set<PartClass> ordered;
  for (std::size_t i = 0; i < order.size(); ++i) {
    JsonNode o = order.at(i);
    o.allowOnly({"class", "n_attempts"});
    CollectionStep step;
    step.part_class = o.at("class").partClass();
    if (!ordered.insert(step.part_class).second) o.at("class").fail("class listed twice");
    step.n_attempts = o.at("n_attempts").integerIn(1, kMaxAttempts);
    for (const PartSpec& p : s.parts) step.n_objects += p.part_class == step.part_class ? 1 : 0;
    if (step.n_objects == 0) o.at("class").fail("no part of this class in the scenario");
    const BinSpec* bin = s.binFor(step.part_class);
    if (!bin) o.at("class").fail("no bin for this class");
    step.bin_id = bin->id;
    s.collection_order.push_back(step);
  }
  for (const PartSpec& p : s.parts) {
    if (!ordered.count(p.part_class)) {
      order.fail("class " + std::string(toString(p.part_class)) + " has parts but is not listed");
    }
  }

  s.start_pose = root.at("start_pose").pose2();
  checkBasePose(root.at("start_pose"), s.start_pose, "start pose");

  if (root.has("obstacle_policy")) {
    JsonNode op = root.at("obstacle_policy");
    op.allowOnly({"enabled", "on_drive_to_bin", "on_drive_to_other_side", "ahead_min_m",
                  "ahead_max_m", "lateral_max_m", "lifetime_s", "probability", "shapes"});
    ObstaclePolicy& pol = s.obstacle_policy;
    pol.enabled = op.at("enabled").boolean();
    pol.on_drive_to_bin = op.at("on_drive_to_bin").boolean();
    pol.on_drive_to_other_side = op.at("on_drive_to_other_side").boolean();
    pol.ahead_min_m = op.at("ahead_min_m").positiveAtMost(kMaxObstacleDistance_m);
    pol.ahead_max_m = op.at("ahead_max_m").positiveAtMost(kMaxObstacleDistance_m);
    if (pol.ahead_max_m < pol.ahead_min_m) op.at("ahead_max_m").fail("must be >= ahead_min_m");
    pol.lateral_max_m = op.at("lateral_max_m").numberIn(0.0, kMaxObstacleDistance_m);
    pol.lifetime_s = op.at("lifetime_s").nonNegative();
    pol.probability = op.at("probability").nonNegative();
    if (pol.probability > 1.0) op.at("probability").fail("expected a value in [0, 1]");
    JsonNode shapes = op.at("shapes");
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      JsonNode sh = shapes.at(i);
      std::string kind = sh.string("kind");
      ObstacleShapeSpec spec;
      if (kind == "box") {
        sh.allowOnly({"kind", "size_m"});
        spec.kind = ObstacleShapeSpec::Kind::kBox;
        spec.size_m = sh.at("size_m").sizes3(kMaxObstacleSide_m);
      } else if (kind == "cylinder") {
        sh.allowOnly({"kind", "radius_m", "height_m"});
        spec.kind = ObstacleShapeSpec::Kind::kCylinder;
        double r = sh.at("radius_m").positiveAtMost(0.5 * kMaxObstacleSide_m);
        spec.size_m =
            Eigen::Vector3d(2 * r, 2 * r, sh.at("height_m").positiveAtMost(kMaxObstacleSide_m));
      } else {
        sh.at("kind").fail("expected \"box\" or \"cylinder\"");
      }
      pol.shapes.push_back(spec);
    }
    if (pol.enabled && pol.shapes.empty())
      shapes.fail("an enabled policy needs at least one shape");
  }
  if (root.has("lighting")) s.lighting = readLighting(root.at("lighting"));
  return s;
}

std::vector<SceneBody> staticSceneBodies(const Scenario& s) {
  std::vector<SceneBody> out;
  auto add = [&](const std::string& name, std::vector<Shape> shapes,
                 const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity()) {
    SceneBody b;
    b.id = static_cast<int>(out.size());
    b.name = name;
    b.kind = BodyKind::kStatic;
    b.shapes = std::move(shapes);
    b.X_WB = X_WB;
    b.pose_version = 1;
    out.push_back(std::move(b));
  };
  Eigen::Vector2d lo = s.workspace_min_m, hi = s.workspace_max_m;
  Eigen::Vector2d mid = 0.5 * (lo + hi), ext = hi - lo;
  double t = s.wall_thickness_m, h = s.wall_height_m;
  Rgb floor_color{0.45, 0.45, 0.47}, wall_color{0.85, 0.85, 0.80};
  add("floor", {boxShape({mid.x(), mid.y(), -0.05}, {ext.x() + 2 * t, ext.y() + 2 * t, 0.1}, 0,
                         floor_color)});
  add("walls", {boxShape({mid.x(), hi.y() + t / 2, h / 2}, {ext.x() + 2 * t, t, h}, 0, wall_color),
                boxShape({mid.x(), lo.y() - t / 2, h / 2}, {ext.x() + 2 * t, t, h}, 0, wall_color),
                boxShape({hi.x() + t / 2, mid.y(), h / 2}, {t, ext.y(), h}, 0, wall_color),
                boxShape({lo.x() - t / 2, mid.y(), h / 2}, {t, ext.y(), h}, 0, wall_color)});
  const TraySpec& tr = s.tray;
  double table_h = tr.floor_top_z_m - tr.floor_thickness_m;
  add("table", {boxShape({tr.center_m.x(), tr.center_m.y(), table_h / 2},
                         {tr.table_size_m.x(), tr.table_size_m.y(), table_h}, 0, tr.table_color)});
  double wt = tr.wall_thickness_m, wh = tr.wall_height_m;
  Eigen::Vector2d o = tr.outer_size_m;
  double zf = tr.floor_top_z_m - tr.floor_thickness_m / 2, zw = tr.floor_top_z_m + wh / 2;
  double wall_z = wh + tr.floor_thickness_m;  // walls stand on the table, beside the floor plate
  double zw2 = tr.floor_top_z_m - tr.floor_thickness_m + wall_z / 2;
  (void)zw;
  Eigen::Vector2d c = tr.center_m;
  add("tray",
      {boxShape({c.x(), c.y(), zf}, {o.x() - 2 * wt, o.y() - 2 * wt, tr.floor_thickness_m}, 0,
                tr.tray_color),
       boxShape({c.x(), c.y() + o.y() / 2 - wt / 2, zw2}, {o.x(), wt, wall_z}, 0, tr.tray_color),
       boxShape({c.x(), c.y() - o.y() / 2 + wt / 2, zw2}, {o.x(), wt, wall_z}, 0, tr.tray_color),
       boxShape({c.x() + o.x() / 2 - wt / 2, c.y(), zw2}, {wt, o.y() - 2 * wt, wall_z}, 0,
                tr.tray_color),
       boxShape({c.x() - o.x() / 2 + wt / 2, c.y(), zw2}, {wt, o.y() - 2 * wt, wall_z}, 0,
                tr.tray_color)});
  for (const StaticBodySpec& sb : s.static_bodies) {
    std::vector<Shape> shapes;
    for (const StaticBox& b : sb.boxes)
      shapes.push_back(boxShape(b.center_m, b.size_m, b.yaw_rad, sb.color));
    add(sb.name, shapes);
  }
  for (const BinSpec& bin : s.bins) {
    Eigen::Vector3d sz = bin.size_m;
    double bt = bin.wall_thickness_m, bf = bin.floor_thickness_m;
    std::vector<Shape> shapes = {
        boxShape({0, 0, bf / 2}, {sz.x(), sz.y(), bf}, 0, bin.color),
        boxShape({sz.x() / 2 - bt / 2, 0, sz.z() / 2}, {bt, sz.y(), sz.z()}, 0, bin.color),
        boxShape({-sz.x() / 2 + bt / 2, 0, sz.z() / 2}, {bt, sz.y(), sz.z()}, 0, bin.color),
        boxShape({0, sz.y() / 2 - bt / 2, sz.z() / 2}, {sz.x() - 2 * bt, bt, sz.z()}, 0, bin.color),
        boxShape({0, -sz.y() / 2 + bt / 2, sz.z() / 2}, {sz.x() - 2 * bt, bt, sz.z()}, 0,
                 bin.color)};
    add(bin.id, shapes, poseOnFloor(bin.pose, 0.0));
  }
  return out;
}

}  // namespace evb::sim
