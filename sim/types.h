// Plain data that sim publishes to perception, planning, skills and the server: poses, part
// classes, scene geometry, sensor frames and occupancy grids. No Simbody or Embree types appear
// here.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace evb::sim {

/// A planar pose of the mobile base in the map frame W: position (m) and heading (rad).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

/// A body-frame velocity of the holonomic base: vx forward, vy left (m/s), wz yaw rate (rad/s).
/// The one type for base velocity commands and readings, from the navigator to the drive.
struct BaseTwist {
  double vx = 0.0;
  double vy = 0.0;
  double wz = 0.0;
};

/// Speed and acceleration limits of the holonomic base (body frame); the robot JSON gives them.
struct BaseLimits {
  double max_linear_speed_mps = 0.9;
  double max_angular_speed_radps = 0.4;
  double max_linear_accel_mps2 = 2.0;
  double max_angular_accel_radps2 = 1.5;
};

inline constexpr int kArmDof = 7;
/// Joint angles of the 7 arm joints (rad), iiwa_joint_1 first.
using ArmConfig = Eigen::Matrix<double, kArmDof, 1>;

/// The configuration of a joint-position list (the World's encoders), missing joints at 0.
inline ArmConfig toArmConfig(const std::vector<double>& q_rad) {
  ArmConfig q = ArmConfig::Zero();
  for (int i = 0; i < kArmDof && i < static_cast<int>(q_rad.size()); ++i) q[i] = q_rad[i];
  return q;
}

/// A timed joint trajectory of the arm, from the planners' timing to the arm's controller.
/// times_s are relative to the moment it is commanded, start at or after 0 and increase strictly;
/// positions_rad has one configuration per time, velocities_radps is empty or one per time.
/// Between points the motion is a cubic Hermite spline (finite-difference velocities, at rest at
/// both ends, when none are given); after the last point the arm holds the last position.
struct JointTrajectory {
  std::vector<double> times_s;
  std::vector<ArmConfig> positions_rad;
  std::vector<ArmConfig> velocities_radps;

  bool empty() const { return times_s.empty(); }
  double duration_s() const { return times_s.empty() ? 0.0 : times_s.back(); }
  /// Position at time t (clamped to the ends), interpolated as the controller follows it (cubic
  /// Hermite on the given velocities, which must be present).
  ArmConfig positionAt(double t_s) const;
};

/// A point in a camera image, in pixels: u to the right, v down, (0, 0) the top-left corner of
/// the top-left pixel. Clicks of the operator, projections of model points.
struct ImagePoint {
  double u = 0.0;
  double v = 0.0;
};

/// The four classes of parts of the battery pack, in the paper's collection order.
enum class PartClass { kCoverPlateA, kCoverPlateB, kBatteryModule, kLBracket };

/// "cover_plate_a", "cover_plate_b", "battery_module", "l_bracket".
std::string_view toString(PartClass part_class);
/// The inverse of toString; nullopt for an unknown name.
std::optional<PartClass> partClassFromString(std::string_view name);
inline constexpr PartClass kAllPartClasses[] = {PartClass::kCoverPlateA, PartClass::kCoverPlateB,
                                                PartClass::kBatteryModule, PartClass::kLBracket};

/// An sRGB colour with components in [0, 1], used for rendering.
struct Rgb {
  float r = 0.7f;
  float g = 0.7f;
  float b = 0.7f;
};

/// A triangle mesh in its body's frame (metres), shared between bodies that use the same geometry.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside
};

/// One primitive of a body's geometry, placed at X_BS in the body frame B.
struct Shape {
  enum class Kind { kBox, kCylinder, kMesh };
  Kind kind = Kind::kBox;
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();  // kBox
  double radius_m = 0.0;                                     // kCylinder (axis along z)
  double length_m = 0.0;                                     // kCylinder
  std::shared_ptr<const TriangleMesh> mesh;                  // kMesh
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  Rgb color;
};

/// What a body is, which tells sensors and planners how to treat it.
enum class BodyKind { kStatic, kRobot, kPart, kObstacle };

/// A rigid body of the world as the sensors and planners see it.
struct SceneBody {
  int id = -1;       // stable for the life of the World; never reused
  std::string name;  // "table", "iiwa_link_3", "battery_module_2", "obstacle_1", ...
  BodyKind kind = BodyKind::kStatic;
  std::vector<Shape> shapes;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  /// Bumped by the World whenever this body's X_WB changes, so mirrors recommit only what moved.
  std::uint64_t pose_version = 0;
};

/// Every body of the world with its shapes and current pose.
/// `structure_version` changes when bodies are added or removed (an obstacle spawns, ...).
struct SceneGeometry {
  std::vector<SceneBody> bodies;
  std::uint64_t structure_version = 0;
  double time_s = 0.0;
};

/// Pinhole intrinsics of the RGB-D camera (no distortion); depth valid in [min, max].
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 614.0;
  double fy = 614.0;
  double cx = 320.0;
  double cy = 240.0;
  double min_depth_m = 0.2;
  double max_depth_m = 10.0;
};

/// One RGB-D frame of the eye-in-hand camera. Images are row-major, top-left first.
/// X_WC_true is ground truth, for metrics only; the robot estimates its camera pose itself.
struct RgbdFrame {
  std::uint64_t frame_number = 0;
  double time_s = 0.0;
  CameraIntrinsics intrinsics;
  std::vector<std::uint8_t> rgb;  // width * height * 3, sRGB
  std::vector<float> depth_m;     // width * height, z along the optical axis; 0 = invalid
  Eigen::Isometry3d X_WC_true = Eigen::Isometry3d::Identity();
};

/// One sweep of a 2D laser scanner. Beam i points at angle_min_rad + i * angle_increment_rad in
/// the scanner frame L (x forward, z up); a range outside [range_min_m, range_max_m] is no return.
struct LaserScan {
  std::string frame;  // "laser_front", "laser_rear"
  double time_s = 0.0;
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.1;
  double range_max_m = 29.0;
  std::vector<float> ranges_m;
  Eigen::Isometry3d X_BL = Eigen::Isometry3d::Identity();       // mounting pose on the base
  Eigen::Isometry3d X_WL_true = Eigen::Isometry3d::Identity();  // ground truth, metrics only
};

/// A 2D occupancy grid in the ROS map_server convention: cell (0, 0) is at `origin` (its lower-left
/// corner), rows go along +y. Values: 0 free, 100 occupied, -1 unknown.
struct OccupancyGrid {
  double resolution_m = 0.05;
  int width = 0;
  int height = 0;
  Pose2 origin;                    // pose of cell (0, 0)'s lower-left corner in W
  std::vector<std::int8_t> cells;  // width * height, row-major from the bottom row

  std::int8_t at(int ix, int iy) const { return cells[static_cast<std::size_t>(iy) * width + ix]; }
};

}  // namespace evb::sim
