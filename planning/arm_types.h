// Plain value types shared by the arm planners: failure reasons, limits and the conversion of a
// planar base pose to a 3D pose (configurations and trajectories are sim/types.h's).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string_view>
#include <vector>

#include "sim/types.h"

namespace evb::planning {

using sim::ArmConfig;
using sim::JointTrajectory;
using sim::kArmDof;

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
