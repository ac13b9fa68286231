// Computed view points, viewing configuration, candidate base poses and place poses.
//
// The robot stands beside a long side of the table with its arm side (base -y) towards it, as the
// paper's KMR iiwa does; view points and candidates differ only in where along the side it stands.
// Everything is derived from the tray, the static scene and the robot model, never from the parts.
#include "planning/cell_poses.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "planning/arm_types.h"
#include "planning/astar.h"
#include "planning/collision_model.h"
#include "planning/costmap.h"
#include "planning/grasp_planner.h"
#include "planning/kinematics.h"
#include "planning/nav_types.h"
#include "planning/occupancy_map.h"
#include "planning/part_geometry.h"

namespace evb::planning {
namespace {

// A point on the side line and the sign of the side: +1 for the long side at +y ("top").
struct Side {
  const char* name;
  double sign;
};
constexpr Side kSides[] = {{"top", 1.0}, {"bottom", -1.0}};

std::string fixed(double v, int digits = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

[[noreturn]] void fail(const sim::Scenario& s, const std::string& where, const std::string& what) {
  throw sim::ScenarioError(s.source_path, where, what);
}

double round4(double v) { return std::round(v * 1e4) / 1e4; }

sim::Pose2 rounded(const sim::Pose2& p) { return {round4(p.x), round4(p.y), p.yaw}; }

// The half extent of the table block (or the tray, when it overhangs) along x and y.
Eigen::Vector2d tableHalfSize(const sim::TraySpec& tray) {
  return 0.5 * tray.table_size_m.cwiseMax(tray.outer_size_m);
}

/// The robot's geometry and a collision model of the static scene, shared by every computation.
class CellGeometry {
 public:
  CellGeometry(const sim::Scenario& scenario, const sim::RobotModel& robot,
               const CellPosesOptions& options)
      : scenario_(scenario),
        robot_(robot),
        options_(options),
        kinematics_(robot),
        collision_(kinematics_) {
    sim::SceneGeometry scene;
    scene.bodies = sim::staticSceneBodies(scenario);
    scene.structure_version = 1;
    collision_.setScene(scene);
    p_B_shoulder_ = robot.framePoseInBase("iiwa_link_2", robot.armHome()).translation();
  }

  const Kinematics& kinematics() const { return kinematics_; }
  CollisionModel& collision() { return collision_; }
  const Eigen::Vector3d& shoulderInBase() const { return p_B_shoulder_; }

  /// The base centre's distance from the tray's centre line along y when beside a long side.
  double sideOffset() const {
    return tableHalfSize(scenario_.tray).y() + options_.side_clearance_m +
           0.5 * robot_.footprint_m().y();
  }

  /// The base pose beside `side` with the shoulder at x = shoulder_x (W).
  sim::Pose2 sidePose(const Side& side, double shoulder_x) const {
    const double y = scenario_.tray.center_m.y() + side.sign * sideOffset();
    // Top: yaw 0, base -y towards the table; bottom: yaw pi, the shoulder's x offset flips.
    return side.sign > 0 ? sim::Pose2{shoulder_x - p_B_shoulder_.x(), y, 0.0}
                         : sim::Pose2{shoulder_x + p_B_shoulder_.x(), y, M_PI};
  }

  Eigen::Vector2d shoulderAt(const sim::Pose2& base) const {
    return Eigen::Vector2d(base.x, base.y) + Eigen::Rotation2Dd(base.yaw) * p_B_shoulder_.head<2>();
  }

  /// The arm, with the base at `base`, free of the static scene and of itself.
  bool armFree(const sim::Pose2& base, const ArmConfig& q) {
    collision_.setBasePose(base);
    return collision_.isValid(q);
  }

  /// A collision-free IK solution for the cup pointing straight down at p_W (W), base at `base`.
  bool reachesDown(const sim::Pose2& base, const Eigen::Vector3d& p_W, const ArmConfig& q_ref) {
    collision_.setBasePose(base);
    Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
    X_WE.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X_WE.translation() = p_W;
    const Eigen::Isometry3d X_BE = toIsometry(base).inverse() * X_WE;
    IkOptions ik;
    ik.free_axis_rotation = true;
    ik.max_seeds = 12;
    ik.max_solutions = 1;
    const IkResult r = kinematics_.solveIk(
        X_BE, q_ref, ik, [&](const ArmConfig& q) { return collision_.isValid(q); });
    return r.ok;
  }

 private:
  const sim::Scenario& scenario_;
  const sim::RobotModel& robot_;
  const CellPosesOptions& options_;
  Kinematics kinematics_;
  CollisionModel collision_;
  Eigen::Vector3d p_B_shoulder_ = Eigen::Vector3d::Zero();
};

// The floor rectangle a camera at X_WC sees on the plane z = floor_z: the largest axis-aligned
// box inside the four corner rays' intersections (the camera looks nearly straight down).
ViewFootprint footprintOf(const Eigen::Isometry3d& X_WC, const sim::CameraIntrinsics& k,
                          double floor_z) {
  ViewFootprint f;
  std::vector<Eigen::Vector2d> corners;
  for (const auto& [u, v] : {std::pair<double, double>{0.0, 0.0},
                             {static_cast<double>(k.width), 0.0},
                             {static_cast<double>(k.width), static_cast<double>(k.height)},
                             {0.0, static_cast<double>(k.height)}}) {
    const Eigen::Vector3d ray_C((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    const Eigen::Vector3d ray_W = X_WC.linear() * ray_C;
    const Eigen::Vector3d o_W = X_WC.translation();
    if (ray_W.z() > -1e-6) return f;  // a corner ray misses the floor: an empty footprint
    const double t = (floor_z - o_W.z()) / ray_W.z();
    corners.push_back((o_W + t * ray_W).head<2>());
  }
  // Pair the corners by which side of the camera's centre they fall on, per axis.
  const Eigen::Vector2d c = X_WC.translation().head<2>();
  double lo_x = -std::numeric_limits<double>::infinity(), hi_x = -lo_x;
  double lo_y = lo_x, hi_y = hi_x;
  for (const Eigen::Vector2d& p : corners) {
    if (p.x() < c.x())
      lo_x = std::max(lo_x, p.x());
    else
      hi_x = std::min(hi_x, p.x());
    if (p.y() < c.y())
      lo_y = std::max(lo_y, p.y());
    else
      hi_y = std::min(hi_y, p.y());
  }
  f.min_W = Eigen::Vector2d(lo_x, lo_y);
  f.max_W = Eigen::Vector2d(hi_x, hi_y);
  return f;
}

// The camera optical frame looking straight down, image x along the base's x, tilted about the
// base's x axis by `tilt` so that it looks a little towards the table's centre line (base -y).
Eigen::Matrix3d downwardCamera(double tilt_rad) {
  Eigen::Matrix3d R;
  // Columns: the optical frame's x (image right), y (image down), z (view direction) in B.
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitY();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  return Eigen::AngleAxisd(-tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix() * R;
}

std::vector<double> computeLookAtTable(const sim::Scenario& s, const sim::RobotModel& robot,
                                       CellGeometry& cell, const CellPosesOptions& options) {
  const sim::CameraIntrinsics& k = robot.camera().intrinsics;
  const double h = options.camera_height_m;
  const double footprint_y = h * k.height / k.fy;
  const double inner_half_y = s.tray.innerHalfSize().y();
  if (2.0 * footprint_y < 2.0 * inner_half_y) {
    fail(s, "/tray/outer_size_m",
         "the tray is too wide to see: from its long sides the camera covers " +
             fixed(2.0 * footprint_y, 2) + " m across (" + fixed(footprint_y, 2) +
             " m each), the tray floor is " + fixed(2.0 * inner_half_y, 2) + " m wide");
  }
  // The image's outer edge on the near wall: its far edge then reaches past the centre line by
  // footprint_y - inner_half_y, the band both sides see.
  const sim::Pose2 base = cell.sidePose(kSides[0], s.tray.center_m.x());
  const double cam_y_W = s.tray.center_m.y() + inner_half_y - 0.5 * footprint_y +
                         h * std::tan(options.camera_tilt_rad);
  const Eigen::Vector3d p_B(cell.shoulderInBase().x(), cam_y_W - base.y, s.tray.floor_top_z_m + h);
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = downwardCamera(options.camera_tilt_rad);
  X_BC.translation() = p_B;
  IkOptions ik;
  ik.max_seeds = 48;
  ik.max_solutions = 4;
  const ArmConfig q_ref = sim::toArmConfig(robot.armViewPosture());
  const IkResult r = cell.kinematics().solveIk(
      X_BC, q_ref, ik, [&](const ArmConfig& q) { return cell.armFree(base, q); },
      cell.kinematics().cameraLink());
  if (!r.ok) {
    fail(s, "/look_at_table_rad",
         "no collision-free arm configuration puts the camera " + fixed(h, 2) +
             " m above the tray floor over the middle of its side (" +
             std::to_string(r.converged_rejected) + " in collision); give look_at_table_rad");
  }
  return std::vector<double>(r.q.data(), r.q.data() + r.q.size());
}

// The base pose nearest to `wanted` along its side (5 cm steps towards the table's middle, at most
// `max_shift`) whose footprint is free; nullopt when there is none.
std::optional<sim::Pose2> freeAlongSide(const sim::Scenario& s, const sim::RobotModel& robot,
                                        const CellGeometry& cell, const Side& side,
                                        double shoulder_x, double max_shift) {
  const double towards_middle = shoulder_x > s.tray.center_m.x() ? -1.0 : 1.0;
  for (double shift = 0.0; shift <= max_shift + 1e-9; shift += 0.05) {
    const sim::Pose2 pose = rounded(cell.sidePose(side, shoulder_x + towards_middle * shift));
    if (s.baseFootprintProblem(pose, robot.footprint_m()).empty()) return pose;
  }
  return std::nullopt;
}

std::map<std::string, sim::NamedBasePose> computeViewPoints(const sim::Scenario& s,
                                                            const sim::RobotModel& robot,
                                                            CellGeometry& cell,
                                                            const CellPosesOptions& options) {
  const ArmConfig q_look = sim::toArmConfig(s.look_at_table_rad);
  const Eigen::Isometry3d X_BC = cell.kinematics().cameraPose(q_look);
  const sim::CameraIntrinsics& k = robot.camera().intrinsics;
  const double floor_z = s.tray.floor_top_z_m;
  const double inner_half_x = s.tray.innerHalfSize().x();
  // The images reach past the short walls: a part against a wall is then not at an image's edge,
  // where the tracker cannot be initialised on it.
  const double x0 = s.tray.center_m.x() - inner_half_x - options.view_edge_margin_m;
  const double x1 = s.tray.center_m.x() + inner_half_x + options.view_edge_margin_m;
  std::map<std::string, sim::NamedBasePose> views;
  for (const Side& side : kSides) {
    // Where this side's camera sits relative to the shoulder, and how long its footprint is.
    const sim::Pose2 probe = cell.sidePose(side, s.tray.center_m.x());
    const Eigen::Isometry3d X_WC = toIsometry(probe) * X_BC;
    const ViewFootprint f = footprintOf(X_WC, k, floor_z);
    const double length = f.max_W.x() - f.min_W.x();
    const double cam_minus_shoulder = 0.5 * (f.min_W.x() + f.max_W.x()) - s.tray.center_m.x();
    if (!(length > options.view_overlap_m)) {
      fail(s, "/look_at_table_rad",
           "at this configuration the camera sees " + fixed(std::max(0.0, length), 2) +
               " m of the table's length, no more than the views' overlap of " +
               fixed(options.view_overlap_m, 2) + " m");
    }
    const double span = x1 - x0;
    const int n = span <= length
                      ? 1
                      : 1 + static_cast<int>(std::ceil(
                                (span - length) / (length - options.view_overlap_m) - 1e-9));
    const double step = n > 1 ? (span - length) / (n - 1) : 0.0;
    for (int i = 0; i < n; ++i) {
      const double cam_x = n > 1 ? x0 + 0.5 * length + i * step : s.tray.center_m.x();
      const auto pose = freeAlongSide(s, robot, cell, side, cam_x - cam_minus_shoulder,
                                      0.5 * std::max(step, options.candidate_spacing_m));
      if (!pose) continue;  // the coverage check below says what is then missing
      if (!cell.armFree(*pose, q_look)) continue;
      const std::string id = std::string(side.name) + "_view_" + std::to_string(i + 1);
      views[id] = sim::NamedBasePose{id, *pose, side.name};
    }
  }
  return views;
}

std::map<std::string, sim::NamedBasePose> computeCandidates(const sim::Scenario& s,
                                                            const sim::RobotModel& robot,
                                                            CellGeometry& cell,
                                                            const CellPosesOptions& options) {
  const ArmConfig q_look = sim::toArmConfig(s.look_at_table_rad);
  const double inner_half_x = s.tray.innerHalfSize().x();
  const double inner_half_y = s.tray.innerHalfSize().y();
  // Shoulders from 8 cm inside the short walls, evenly spaced, centred on the tray.
  const double usable = std::max(0.0, 2.0 * inner_half_x - 0.16);
  const int n = 1 + static_cast<int>(std::floor(usable / options.candidate_spacing_m + 1e-9));
  const double first = s.tray.center_m.x() - 0.5 * (n - 1) * options.candidate_spacing_m;
  std::map<std::string, sim::NamedBasePose> candidates;
  for (const Side& side : kSides) {
    int kept = 0;
    for (int i = 0; i < n; ++i) {
      const sim::Pose2 pose = rounded(cell.sidePose(side, first + i * options.candidate_spacing_m));
      if (!s.baseFootprintProblem(pose, robot.footprint_m()).empty()) continue;
      // The arm reaches the floor in front of the shoulder, halfway into the tray.
      const Eigen::Vector2d shoulder = cell.shoulderAt(pose);
      const Eigen::Vector3d p_W(shoulder.x(), s.tray.center_m.y() + side.sign * 0.5 * inner_half_y,
                                s.tray.floor_top_z_m + 0.02);
      if (!cell.reachesDown(pose, p_W, q_look)) continue;
      const std::string id = std::string(side.name) + "_" + std::to_string(++kept);
      candidates[id] = sim::NamedBasePose{id, pose, side.name};
    }
  }
  return candidates;
}

constexpr double kPlaceBackOff_m = 0.8;

// A base pose beside the bin, arm side towards it and the shoulder level with its centre: of the
// four faces the one free (with room to back away), reachable and nearest to the table's centre
// (the shortest drives).
// Whether a part carried on the arm side of a base at `pose` stays clear of the workspace walls
// and the static bodies. The robot drives to the bin with the part where the grasp left it: the
// cup in front of the shoulder (the candidate nearest a part has it within half the candidates'
// spacing sideways, 0.2 m to the arm's reach ahead), the part around the cup out to its
// half-diagonal.
bool carriedPartClear(const sim::Scenario& s, const CellGeometry& cell, const sim::Pose2& pose,
                      double part_radius_m, const CellPosesOptions& options) {
  const double side = 0.5 * options.candidate_spacing_m, reach = options.max_grasp_reach_m;
  const double far = std::sqrt(std::max(0.0, reach * reach - side * side));
  const Eigen::Vector2d cups_B[] = {
      {-side, -0.2}, {side, -0.2}, {-side, -far}, {side, -far}, {0.0, -reach}};
  const Eigen::Vector2d shoulder = cell.shoulderAt(pose);
  const Eigen::Rotation2Dd R_WB(pose.yaw);
  for (const Eigen::Vector2d& cup_B : cups_B) {
    for (int k = 0; k < 16; ++k) {
      const double a = k * M_PI / 8.0;
      const Eigen::Vector2d p_B = cup_B + part_radius_m * Eigen::Vector2d(std::cos(a), std::sin(a));
      const Eigen::Vector2d p = shoulder + R_WB * p_B;
      if ((p.array() < s.workspace_min_m.array()).any() ||
          (p.array() > s.workspace_max_m.array()).any()) {
        return false;
      }
      for (const sim::StaticBodySpec& body : s.static_bodies) {
        for (const sim::StaticBox& box : body.boxes) {
          const Eigen::Vector2d d = Eigen::Rotation2Dd(-box.yaw_rad) * (p - box.center_m.head<2>());
          if ((d.array().abs() <= 0.5 * box.size_m.head<2>().array()).all()) return false;
        }
      }
    }
  }
  return true;
}

// Whether the base can drive between the table and a pose, planned as the navigator plans on
// the survey map (the static scene at laser height). A pose beside a bin in a slot where the base
// cannot turn (between the bin and the table, say) has no such route: the base that drives there
// with a part in the cup cannot place it, and every later part waits behind it.
class RouteCheck {
 public:
  RouteCheck(const sim::Scenario& s, const sim::RobotModel& robot)
      : costmap_(floorPlan(s), [&] {
          CostmapConfig config;
          config.footprint = navRobotParams(robot).footprint;
          return config;
        }()) {
    for (const auto& [id, pose] : s.candidate_base_poses) {
      const bool beside_a_bin = std::any_of(
          s.bins.begin(), s.bins.end(), [&](const auto& bin) { return bin.place_pose_id == id; });
      if (!beside_a_bin) table_poses_.push_back(pose.pose);
    }
  }

  /// True when the routes from every candidate base pose to `pose` are planned: the base comes
  /// to a bin from wherever it grasped the part. (The way back is the same way: the footprint
  /// test does not depend on the direction of travel.)
  bool reachesFromTable(const sim::Pose2& pose) {
    for (const sim::Pose2& p : table_poses_) {
      if (!astar_.plan(costmap_, p, pose).ok) return false;
    }
    return true;
  }

 private:
  // The floor plan at the lasers' height, as the survey map shows it: the table, the static boxes
  // that cross that height, the bins (solid: the base never enters one) and the walls around the
  // workspace. A cell is occupied when a rectangle overlaps it (its centre within the rectangle
  // grown by half a cell).
  static std::shared_ptr<const OccupancyMap> floorPlan(const sim::Scenario& s) {
    constexpr double kResolution = 0.05, kMargin = 0.25, kLaserHeight = 0.117;
    struct Rect {
      Eigen::Vector2d centre, half;
      double yaw;
    };
    std::vector<Rect> rects;
    rects.push_back(
        {s.tray.center_m, 0.5 * s.tray.table_size_m.cwiseMax(s.tray.outer_size_m), 0.0});
    for (const sim::StaticBodySpec& body : s.static_bodies) {
      for (const sim::StaticBox& box : body.boxes) {
        if (std::abs(box.center_m.z() - kLaserHeight) > 0.5 * box.size_m.z()) continue;
        rects.push_back({box.center_m.head<2>(), 0.5 * box.size_m.head<2>(), box.yaw_rad});
      }
    }
    for (const sim::BinSpec& bin : s.bins) {
      rects.push_back({{bin.pose.x, bin.pose.y}, 0.5 * bin.size_m.head<2>(), bin.pose.yaw});
    }
    sim::OccupancyGrid grid;
    grid.resolution_m = kResolution;
    grid.origin = {s.workspace_min_m.x() - kMargin, s.workspace_min_m.y() - kMargin, 0.0};
    grid.width = static_cast<int>(
        std::ceil((s.workspace_max_m.x() - s.workspace_min_m.x() + 2 * kMargin) / kResolution));
    grid.height = static_cast<int>(
        std::ceil((s.workspace_max_m.y() - s.workspace_min_m.y() + 2 * kMargin) / kResolution));
    grid.cells.assign(static_cast<std::size_t>(grid.width) * grid.height, 0);
    const double grow = 0.5 * kResolution;
    for (int iy = 0; iy < grid.height; ++iy) {
      for (int ix = 0; ix < grid.width; ++ix) {
        const Eigen::Vector2d c(grid.origin.x + (ix + 0.5) * kResolution,
                                grid.origin.y + (iy + 0.5) * kResolution);
        bool occupied = (c.array() < s.workspace_min_m.array() + grow).any() ||
                        (c.array() > s.workspace_max_m.array() - grow).any();
        for (std::size_t k = 0; !occupied && k < rects.size(); ++k) {
          const Eigen::Vector2d d = Eigen::Rotation2Dd(-rects[k].yaw) * (c - rects[k].centre);
          occupied = (d.array().abs() <= rects[k].half.array() + grow).all();
        }
        grid.cells[static_cast<std::size_t>(iy) * grid.width + ix] = occupied ? 100 : 0;
      }
    }
    return std::make_shared<const OccupancyMap>(std::move(grid));
  }

  Costmap costmap_;
  AStar astar_;
  std::vector<sim::Pose2> table_poses_;
};

sim::NamedBasePose computePlacePose(const sim::Scenario& s, const sim::RobotModel& robot,
                                    CellGeometry& cell, RouteCheck& routes, const sim::BinSpec& bin,
                                    std::size_t index, double part_radius_m,
                                    const CellPosesOptions& options) {
  const double half_base_y = 0.5 * robot.footprint_m().y();
  const Eigen::Vector2d c(bin.pose.x, bin.pose.y);
  const ArmConfig q_look = sim::toArmConfig(s.look_at_table_rad);
  std::vector<std::pair<double, sim::Pose2>> usable;  // distance to the tray's centre, pose
  std::string why = "no face of the bin has room for the base to stand and back away 0.8 m";
  for (int face = 0; face < 4; ++face) {
    const double normal_yaw = bin.pose.yaw + face * M_PI_2;
    const Eigen::Vector2d n(std::cos(normal_yaw), std::sin(normal_yaw));
    const double half_extent = 0.5 * (face % 2 == 0 ? bin.size_m.x() : bin.size_m.y());
    sim::Pose2 pose;
    pose.yaw = std::remainder(normal_yaw - M_PI_2, 2.0 * M_PI);  // base +y along n, -y at the bin
    const Eigen::Vector2d centre = c + n * (half_extent + options.side_clearance_m + half_base_y);
    // Shift along the face so that the shoulder is level with the bin's centre.
    const Eigen::Vector2d t(-n.y(), n.x());
    const Eigen::Vector2d shoulder_offset =
        Eigen::Rotation2Dd(pose.yaw) * cell.shoulderInBase().head<2>();
    const Eigen::Vector2d p = centre - t * t.dot(shoulder_offset);
    pose.x = p.x();
    pose.y = p.y();
    pose = rounded(pose);
    // Room to drive in and out: the base backs straight away from the bin for 0.8 m, free all the
    // way (a slot between the bin and the table leaves the navigator no room to turn).
    bool free = true;
    for (double back = 0.0; free && back <= kPlaceBackOff_m + 1e-9; back += 0.2) {
      const sim::Pose2 moved{pose.x + back * n.x(), pose.y + back * n.y(), pose.yaw};
      free = s.baseFootprintProblem(moved, robot.footprint_m()).empty();
    }
    if (!free) continue;
    if (!carriedPartClear(s, cell, pose, part_radius_m, options)) {
      why = "no free face leaves room for a carried part (up to " +
            fixed(options.max_grasp_reach_m + part_radius_m, 2) +
            " m ahead of the shoulder) clear of the walls and static bodies";
      continue;
    }
    if ((cell.shoulderAt(pose) - c).norm() > options.max_place_reach_m) {
      why = "the arm does not reach the bin's centre from any free side";
      continue;
    }
    const Eigen::Vector3d above(c.x(), c.y(), bin.size_m.z() + 0.25);
    if (!cell.reachesDown(pose, above, q_look)) {
      why = "no collision-free arm configuration above the bin from any free side";
      continue;
    }
    usable.emplace_back((p - s.tray.center_m).norm(), pose);
  }
  if (usable.empty()) {
    fail(s, "/bins/" + std::to_string(index) + "/pose", "bin \"" + bin.id + "\": " + why);
  }
  // The side nearest the tray among those the base drives to from the table (the routes are
  // planned for the nearest sides first, until one has them); the nearest side when none has.
  std::stable_sort(usable.begin(), usable.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first - 1e-9; });
  sim::Pose2 best = usable.front().second;
  for (const auto& [distance, pose] : usable) {
    if (routes.reachesFromTable(pose)) {
      best = pose;
      break;
    }
  }
  const std::string side = best.y >= s.tray.center_m.y() ? "top" : "bottom";
  return sim::NamedBasePose{"place_" + std::string(sim::toString(bin.part_class)), best, side};
}

// Every 5 cm cell of the inner tray floor lies in some view point's footprint.
void checkCoverage(const sim::Scenario& s, const std::vector<ViewFootprint>& footprints) {
  const Eigen::Vector2d half = s.tray.innerHalfSize();
  constexpr double kCell = 0.05;
  const int nx = std::max(1, static_cast<int>(std::ceil(2.0 * half.x() / kCell)));
  const int ny = std::max(1, static_cast<int>(std::ceil(2.0 * half.y() / kCell)));
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector2d p =
          s.tray.center_m - half +
          Eigen::Vector2d((i + 0.5) * 2.0 * half.x() / nx, (j + 0.5) * 2.0 * half.y() / ny);
      const bool seen = std::any_of(footprints.begin(), footprints.end(),
                                    [&](const ViewFootprint& f) { return f.contains(p); });
      if (!seen) {
        fail(s, "/view_points",
             "no view point sees the tray floor at (" + fixed(p.x(), 2) + ", " + fixed(p.y(), 2) +
                 "): the static scene or the workspace leaves the base no room there");
      }
    }
  }
}

// Every part whole in some view point's image: each corner of its bounding box, its top as well as
// its bottom (a tall part's top reaches farther out in the image than its footprint), 8 px
// inside the image: the tracker's init points must lie 4 px inside, and the estimate the robot
// starts from is a few pixels off. A part no image shows whole is never detected.
constexpr double kInViewMarginPx = 8.0;

void checkPartsInView(const sim::Scenario& s, const sim::RobotModel& robot,
                      const sim::PartCatalog& catalog) {
  const Kinematics kinematics(robot);
  const Eigen::Isometry3d X_BC = kinematics.cameraPose(sim::toArmConfig(s.look_at_table_rad));
  const sim::CameraIntrinsics& k = robot.camera().intrinsics;
  std::vector<Eigen::Isometry3d> X_CW;
  for (const auto& [id, view] : s.view_points)
    X_CW.push_back((toIsometry(view.pose) * X_BC).inverse());
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    const sim::PartSpec& part = s.parts[i];
    const sim::PartClassSpec& spec = catalog.at(part.part_class);
    const Eigen::Vector3d lo = spec.bbox_min_O_m, hi = spec.bbox_max_O_m;
    const bool whole = std::any_of(X_CW.begin(), X_CW.end(), [&](const Eigen::Isometry3d& X) {
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d p_O((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                                  (c & 4) ? hi.z() : lo.z());
        const Eigen::Vector3d p_C = X * (part.X_WO * p_O);
        if (p_C.z() < 0.05) return false;
        const double u = k.fx * p_C.x() / p_C.z() + k.cx, v = k.fy * p_C.y() / p_C.z() + k.cy;
        if (u < kInViewMarginPx || v < kInViewMarginPx || u > k.width - 1 - kInViewMarginPx ||
            v > k.height - 1 - kInViewMarginPx) {
          return false;
        }
      }
      return true;
    });
    if (!whole) {
      fail(s, "/parts/" + std::to_string(i) + "/pose",
           "part \"" + part.id +
               "\" is seen whole from no view point (its bounding box 8 px inside the image): it "
               "lies across the band of the tray that neither long side's camera sees whole, or "
               "against a wall beyond the images");
    }
  }
}

// The loader's rule for hand-written candidates, for computed ones: every grasp point within the
// arm's horizontal reach of some candidate's shoulder.
void checkPartsNearCandidates(const sim::Scenario& s, const sim::PartCatalog& catalog,
                              const CellGeometry& cell, const CellPosesOptions& options) {
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    const sim::PartSpec& part = s.parts[i];
    const Eigen::Vector3d g = part.X_WO * catalog.at(part.part_class).grasp_face_center_m;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [id, c] : s.candidate_base_poses) {
      best = std::min(best, (cell.shoulderAt(c.pose) - g.head<2>()).norm());
    }
    if (best > options.max_grasp_reach_m) {
      fail(s, "/parts/" + std::to_string(i) + "/pose",
           "part \"" + part.id + "\" is out of reach: its grasp point is " + fixed(best) +
               " m from the nearest computed candidate pose's shoulder (at most " +
               fixed(options.max_grasp_reach_m, 2) + " m)");
    }
  }
}

}  // namespace

CellPosesSummary completeCellPoses(sim::Scenario& s, const sim::RobotModel& robot,
                                   const CellPosesOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  CellPosesSummary summary;
  CellGeometry cell(s, robot, options);
  if (s.look_at_table_rad.empty()) {
    s.look_at_table_rad = computeLookAtTable(s, robot, cell, options);
    summary.look_at_table = true;
  }
  if (s.view_points.empty()) {
    s.view_points = computeViewPoints(s, robot, cell, options);
    summary.view_points = true;
    if (s.view_points.empty()) {
      fail(s, "/view_points", "no base pose beside the long sides is free to view the tray from");
    }
    checkCoverage(s, viewFootprints(s, robot));
  }
  if (s.candidate_base_poses.empty()) {
    s.candidate_base_poses = computeCandidates(s, robot, cell, options);
    summary.candidate_base_poses = true;
    if (s.candidate_base_poses.empty()) {
      fail(s, "/candidate_base_poses",
           "no base pose beside the long sides is free and reaches the tray floor");
    }
  }
  const sim::PartCatalog catalog = sim::PartCatalog::load(s.catalog_file);
  if (summary.view_points) checkPartsInView(s, robot, catalog);
  if (summary.candidate_base_poses) checkPartsNearCandidates(s, catalog, cell, options);
  // The farthest a carried part reaches from the shoulder: a grasp at full reach, plus the
  // largest footprint half-diagonal of the catalogue (not only of the parts present, so that the
  // poses of a cell do not change with its parts).
  double part_radius = 0.0;
  for (const sim::PartClass part_class : sim::kAllPartClasses) {
    const sim::PartClassSpec& spec = catalog.at(part_class);
    part_radius =
        std::max(part_radius, 0.5 * (spec.bbox_max_O_m - spec.bbox_min_O_m).head<2>().norm());
  }
  std::optional<RouteCheck> routes;
  for (std::size_t i = 0; i < s.bins.size(); ++i) {
    sim::BinSpec& bin = s.bins[i];
    if (!bin.place_pose_id.empty()) continue;
    if (!routes) routes.emplace(s, robot);
    sim::NamedBasePose place =
        computePlacePose(s, robot, cell, *routes, bin, i, part_radius, options);
    if (s.view_points.count(place.id) || s.candidate_base_poses.count(place.id)) {
      place.id = "place_" + bin.id;  // a hand-written pose already has the class's name
    }
    bin.place_pose_id = place.id;
    s.candidate_base_poses[place.id] = place;
    summary.place_poses.push_back(bin.id);
  }
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

std::vector<ViewFootprint> viewFootprints(const sim::Scenario& s, const sim::RobotModel& robot) {
  const Kinematics kinematics(robot);
  const Eigen::Isometry3d X_BC = kinematics.cameraPose(sim::toArmConfig(s.look_at_table_rad));
  std::vector<ViewFootprint> out;
  for (const auto& [id, view] : s.view_points) {
    ViewFootprint f =
        footprintOf(toIsometry(view.pose) * X_BC, robot.camera().intrinsics, s.tray.floor_top_z_m);
    f.view_point = id;
    out.push_back(f);
  }
  return out;
}

void checkPartsReachable(const sim::Scenario& s, const sim::RobotModel& robot,
                         const sim::PartCatalog& catalog) {
  checkPartsInView(s, robot, catalog);
  const std::map<sim::PartClass, PartGeometry> geometries = loadPartGeometries(s.catalog_file);
  CellPosesOptions options;
  CellGeometry cell(s, robot, options);
  GraspPlanner grasp(cell.collision());
  const ArmConfig q_look = sim::toArmConfig(s.look_at_table_rad);
  // Each part is checked with its own body in the scene, as the robot's grasp planner has it: the
  // approach must clear the part's other faces (the bracket's leg). Its neighbours are left out:
  // the robot may take them away first.
  sim::SceneGeometry scene;
  scene.bodies = sim::staticSceneBodies(s);
  int part_body_id = 0;
  for (const sim::SceneBody& body : scene.bodies)
    part_body_id = std::max(part_body_id, body.id + 1);
  scene.bodies.emplace_back();
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    const sim::PartSpec& part = s.parts[i];
    const std::string where = "/parts/" + std::to_string(i) + "/pose";
    const PartGeometry& geometry = geometries.at(part.part_class);
    sim::SceneBody& own = scene.bodies.back();
    own.id = part_body_id;
    own.name = part.id;
    own.kind = sim::BodyKind::kPart;
    own.shapes = geometry.shapes_O;
    own.X_WB = part.X_WO;
    ++scene.structure_version;
    cell.collision().setScene(scene);
    bool reachable = false;
    std::string last;
    for (const auto& [id, candidate] : s.candidate_base_poses) {
      // Place poses stand beside bins, not the table.
      if ((cell.shoulderAt(candidate.pose) - part.X_WO.translation().head<2>()).norm() >
          options.max_grasp_reach_m + 0.3) {
        continue;
      }
      cell.collision().setBasePose(candidate.pose);
      const Reachability r =
          grasp.isReachable(part.X_WO, geometry, part_body_id, candidate.pose, q_look);
      if (r.reachable) {
        reachable = true;
        break;
      }
      last = r.message;
    }
    if (!reachable) {
      fail(s, where,
           "part \"" + part.id + "\" is out of reach: no candidate base pose grasps it" +
               (last.empty() ? std::string() : " (" + last + ")"));
    }
  }
}

sim::Scenario loadCompleteScenario(const std::string& path, const std::string& assets_dir,
                                   CellPosesSummary* summary) {
  sim::Scenario s = sim::loadScenario(path, assets_dir);
  const sim::RobotModel robot = sim::RobotModel::load(s.robot_file);
  CellPosesSummary done = completeCellPoses(s, robot);
  if (summary != nullptr) *summary = done;
  return s;
}

}  // namespace evb::planning
