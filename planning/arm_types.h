// Plain value types shared by the arm planners: joint configurations, failure reasons, timed
// joint trajectories and the conversion of a planar base pose to a 3D pose.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string_view>
#include <vector>

#include "sim/types.h"

namespace evb::planning {

inline constexpr int kArmDof = 7;
/// Joint angles of the 7 arm joints (rad), iiwa_joint_1 first.
using ArmConfig = Eigen::Matrix<double, kArmDof, 1>;

/// Why an arm query failed; kNone on success.
enum class ArmFailure {
  kNone,
  kNoIk,                      // no inverse-kinematics solution (or none collision-free)
  kStartInCollision,          // the start configuration violates the collision model
  kGoalInCollision,           // the goal configuration violates the collision model
  kNoPlanInTime,              // the planner found no path within its time limit
  kConstraintNotSatisfiable,  // start or goal (or the path) cannot meet the orientation constraint
  kCartesianPathBlocked,      // the straight-line approach/retreat is in collision or not reachable
  kInvalidInput,              // malformed request (NaN, out of joint limits, ...)
};
std::string_view toString(ArmFailure failure);

/// A time-parameterised joint trajectory sampled at increasing times from 0; positions and
/// velocities are given at every sample (piecewise-constant acceleration between samples).
struct JointTrajectory {
  std::vector<double> times_s;
  std::vector<ArmConfig> positions;
  std::vector<ArmConfig> velocities;

  bool empty() const { return times_s.empty(); }
  double duration_s() const { return times_s.empty() ? 0.0 : times_s.back(); }
  /// Position at time t (clamped to the ends), interpolated as the sim follows it (cubic Hermite).
  ArmConfig positionAt(double t_s) const;
};

/// Position, velocity and acceleration limits of the arm joints.
struct ArmLimits {
  ArmConfig lower_rad = ArmConfig::Constant(-1.0);
  ArmConfig upper_rad = ArmConfig::Constant(1.0);
  ArmConfig max_velocity_radps = ArmConfig::Constant(1.0);
  ArmConfig max_accel_radps2 = ArmConfig::Constant(1.0);
};

/// X_WB of the mobile base's footprint frame (base_link) for a planar pose on the floor.
inline Eigen::Isometry3d toIsometry(const sim::Pose2& pose) {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(pose.x, pose.y, 0.0);
  X_WB.linear() = Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X_WB;
}

/// Angle (rad) between two unit vectors, robust near 0 and pi.
inline double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Radius of the smallest origin-centred sphere holding a shape, in the shape's own frame
/// (X_BS not applied): for motion-resolution and broad-phase bounds.
double boundingRadius(const sim::Shape& shape);

}  // namespace evb::planning
