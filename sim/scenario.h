// A case study loaded from assets/scenarios/*.json: the static scene, the parts, the bins, the
// robot's named base poses and arm configuration, the collection order and the case-B obstacle
// policy.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sim/lighting.h"
#include "sim/part_catalog.h"
#include "sim/scenario_error.h"
#include "sim/types.h"

namespace evb::sim {

/// A box of static geometry: centre (m, in W), full size (m) and a rotation about z.
struct StaticBox {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

/// A named static body (KR500 robot, extra furniture) as a union of boxes, all in W.
struct StaticBodySpec {
  std::string name;
  std::vector<StaticBox> boxes;
  Rgb color;
};

/// The table (a solid block from the floor) and the open tray on it. The tray is axis-aligned in W,
/// centred at (center_x, center_y); its floor's top face is at floor_top_z_m, its walls are
/// wall_height_m above that. Parts lie on the tray floor inside the walls.
struct TraySpec {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d outer_size_m = Eigen::Vector2d(1.6, 1.2);  // along x and y, walls included
  double floor_top_z_m = 0.55;
  double floor_thickness_m = 0.01;
  double wall_height_m = 0.05;
  double wall_thickness_m = 0.02;
  Eigen::Vector2d table_size_m = Eigen::Vector2d(1.6, 1.2);  // the table block under the tray
  Rgb tray_color;
  Rgb table_color;

  /// Inner floor (inside the walls) half sizes along x and y.
  Eigen::Vector2d innerHalfSize() const {
    return 0.5 * outer_size_m - Eigen::Vector2d::Constant(wall_thickness_m);
  }
};

/// An open-top bin standing on the floor: pose of its footprint centre (yaw about z), outer size,
/// wall and floor thickness. It accepts the parts of one class.
struct BinSpec {
  std::string id;  // "bin_cover_plate_a"
  PartClass part_class = PartClass::kCoverPlateA;
  Pose2 pose;                                               // footprint centre on the floor
  Eigen::Vector3d size_m = Eigen::Vector3d(0.6, 0.4, 0.5);  // outer, x along the bin's yaw
  double wall_thickness_m = 0.02;
  double floor_thickness_m = 0.02;
  std::string place_pose_id;  // key of candidate_base_poses from which the robot places into it
                              // ("" until computed when the file leaves it out)
  Rgb color;

  /// True if the point p_W is inside the bin's inner volume (below the rim, above its floor).
  bool containsPoint(const Eigen::Vector3d& p_W, double margin_m = 0.0) const;
};

/// One part at the start: its id ("battery_module_3"), class and pose X_WO lying on the tray floor.
struct PartSpec {
  std::string id;
  PartClass part_class = PartClass::kCoverPlateA;
  Pose2 pose;                                              // in-plane pose on the tray floor
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // derived: z = tray floor top
};

/// A named base pose (view point or candidate grasp/place pose) and the long side it belongs to.
struct NamedBasePose {
  std::string id;
  Pose2 pose;
  std::string side;  // "top" (y > 0) or "bottom" (y < 0); "" when it belongs to neither
};

/// One subtree of the collection: which class, how many parts (derived from `parts`), how many
/// detection/grasp attempts per part, and the bin.
struct CollectionStep {
  PartClass part_class = PartClass::kCoverPlateA;
  int n_objects = 0;
  int n_attempts = 3;
  std::string bin_id;
};

/// The primitive obstacle of case B that appears on the robot's path.
struct ObstacleShapeSpec {
  enum class Kind { kBox, kCylinder };
  Kind kind = Kind::kCylinder;
  Eigen::Vector3d size_m = Eigen::Vector3d(0.5, 0.5, 1.8);  // box: full size; cylinder: 2r, 2r, h
};

/// Case B's seeded policy: when the robot starts driving to a bin or to the other long side, an
/// obstacle appears on its planned path between ahead_min_m and ahead_max_m ahead of it (arc
/// length), shifted sideways by up to lateral_max_m; it is removed after lifetime_s (or never if <=
/// 0).
struct ObstaclePolicy {
  bool enabled = false;
  bool on_drive_to_bin = true;
  bool on_drive_to_other_side = true;
  double ahead_min_m = 1.5;
  double ahead_max_m = 3.0;
  double lateral_max_m = 0.1;
  double lifetime_s = 0.0;
  double probability = 1.0;               // chance that a qualifying drive gets an obstacle
  std::vector<ObstacleShapeSpec> shapes;  // one is chosen at random per spawn
};

/// A whole case study. Plain data, seed-independent; loadScenario() guarantees it is valid:
/// every class has exactly one bin, parts lie inside the tray without overlapping, every referenced
/// pose id exists, and the collection order names each class present exactly once. View points,
/// the viewing configuration, candidate base poses and place poses the file leaves out are empty
/// until planning::completeCellPoses() computes them.
struct Scenario {
  std::string name;  // "case_a"
  std::string description;
  std::string source_path;  // the file it was loaded from
  std::string
      assets_dir;  // the project's assets/ folder, the second place relative paths are looked up
  std::string robot_file;    // absolute path of the robot JSON (assets/robot/kmr_iiwa.json)
  std::string catalog_file;  // absolute path of the part catalogue
  std::string tree_file;     // absolute path of the BT XML (assets/trees/...)

  Eigen::Vector2d workspace_min_m = Eigen::Vector2d(-5, -4);  // inner faces of the enclosing walls
  Eigen::Vector2d workspace_max_m = Eigen::Vector2d(5, 4);
  double wall_height_m = 2.0;
  double wall_thickness_m = 0.1;

  TraySpec tray;
  std::vector<StaticBodySpec> static_bodies;  // KR500s and any extra furniture
  std::vector<BinSpec> bins;
  std::vector<PartSpec> parts;

  std::map<std::string, NamedBasePose> view_points;           // "top", "bottom"
  std::vector<double> look_at_table_rad;                      // 7 joint angles
  std::map<std::string, NamedBasePose> candidate_base_poses;  // the paper's hash table
  std::vector<CollectionStep> collection_order;
  Pose2 start_pose;
  ObstaclePolicy obstacle_policy;
  Lighting lighting;  // how the camera sees the scene; the shipped workshop when not given

  const BinSpec* binFor(PartClass part_class) const;  // nullptr if none (never after load)
  const BinSpec* bin(const std::string& id) const;    // nullptr if unknown
  const PartSpec* part(const std::string& id) const;  // nullptr if unknown
  /// A view point or candidate base pose by id (view points are looked up first).
  std::optional<Pose2> basePose(const std::string& id) const;
  /// Why the robot's base (footprint_m along its x and y) cannot stand at `pose`: "the base
  /// footprint leaves the workspace" or "... is within 2 cm of <table, static body or bin>"; ""
  /// when it can.
  std::string baseFootprintProblem(const Pose2& pose, const Eigen::Vector2d& footprint_m) const;
};

/// Loads and validates a scenario file. The catalogue and robot JSON it names are loaded too (to
/// check part footprints); every problem is a ScenarioError with the JSON path. Relative `robot`,
/// `catalog` and `tree` paths are looked up beside the scenario file first, then in `assets_dir`
/// (the project's assets/; empty means the parent of the scenario file's folder, which is
/// assets/ for assets/scenarios/x.json).
Scenario loadScenario(const std::string& path, const std::string& assets_dir = "");

/// Resolves "case_a", "mini" or a path to a scenario file under <source_root>/assets/scenarios.
std::string scenarioPath(const std::string& name_or_path, const std::string& source_root);

/// The static scene of a scenario as renderable bodies in W (floor, walls, table, tray, static
/// bodies, bins), in a stable order, ids 0..n-1. The World uses the same list; sensors and the
/// occupancy map may build from it without a World.
std::vector<SceneBody> staticSceneBodies(const Scenario& scenario);

/// The footprint of a part at pose X_WO as the 4 corners of its bounding rectangle in W (x, y).
std::vector<Eigen::Vector2d> partFootprint(const PartClassSpec& spec, const Pose2& pose);

}  // namespace evb::sim
