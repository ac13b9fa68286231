// Forward kinematics of the robot's links for the World's queries, the gripper and the wake checks
// (Simbody's own kinematics are only realized while parts are integrated).
#include "sim/detail/robot_links.h"

#include "sim/detail/arm_motion.h"
#include "sim/detail/world_bodies.h"

namespace evb::sim::detail {

const std::vector<Eigen::Isometry3d>& RobotLinks::poses(const RobotModel& robot,
                                                        const double* base_pose,
                                                        const ArmMotion& arm, std::int64_t step,
                                                        double now_s) {
  if (X_WL_step == step) return X_WL;
  double q[16];
  arm.spline().eval(now_s, q, nullptr, nullptr);
  const auto& links = robot.links();
  X_WL[0] = planarPose(base_pose[0], base_pose[1], base_pose[2]);
  for (std::size_t k = 1; k < links.size(); ++k) {
    const RobotLink& l = links[k];
    Eigen::Isometry3d X = X_WL[link_parent[k]] * l.X_PJ;
    if (link_arm_joint[k] >= 0) X = X * Eigen::AngleAxisd(q[link_arm_joint[k]], l.axis);
    X_WL[k] = X;
  }
  X_WL_step = step;
  return X_WL;
}

}  // namespace evb::sim::detail
