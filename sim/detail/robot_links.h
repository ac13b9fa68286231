// The robot's link tree as the World uses it: which Simbody body carries each URDF link (fixed
// links are merged into their parent's body), the links' colliders, and the links' world poses by
// forward kinematics, cached for the substep they were computed at.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <utility>
#include <vector>

#include "sim/detail/contact_model.h"
#include "sim/robot_model.h"

namespace evb::sim::detail {

class ArmMotion;

struct RobotLinks {
  std::vector<int> link_parent;                          // per URDF link
  std::vector<int> link_arm_joint;                       // arm joint index or -1
  std::vector<int> link_body;                            // index into SimbodyModel::robot_mobods
  std::vector<Eigen::Isometry3d> X_BodyLink;             // link frame in its Simbody body
  int cup_link = -1;                                     // the gripper's tool frame
  std::vector<std::pair<int, Collider>> link_colliders;  // (link, collider) of links with any
  std::vector<Eigen::Isometry3d> X_WL;                   // cache of poses()
  std::int64_t X_WL_step = -1;                           // substep X_WL is valid for; -1: none

  /// World poses of every link at substep `step` (time now_s): the base at base_pose (x, y, yaw),
  /// the arm where its motion is at now_s. Computed once per substep unless invalidated.
  const std::vector<Eigen::Isometry3d>& poses(const RobotModel& robot, const double* base_pose,
                                              const ArmMotion& arm, std::int64_t step,
                                              double now_s);
  /// The base or the arm was set directly: recompute on the next poses().
  void invalidate() { X_WL_step = -1; }
};

}  // namespace evb::sim::detail
