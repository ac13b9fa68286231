// Shared setup of the arm tests: the robot model, part geometry and the arm test scene.
#pragma once

#include <string>

#include "planning/collision_model.h"
#include "planning/kinematics.h"
#include "planning/part_geometry.h"
#include "tests/planning/arm_test_scene.h"

namespace evb::planning::testing {

inline const Kinematics& testKinematics() {
  static const Kinematics k = Kinematics(sim::RobotModel::load(std::string(EVB_SOURCE_ROOT) + "/assets/robot/kmr_iiwa.json"));
  return k;
}
inline const std::map<sim::PartClass, PartGeometry>& testGeometry() {
  static const auto g =
      loadPartGeometries(std::string(EVB_SOURCE_ROOT) + "/assets/parts/catalog.json");
  return g;
}
inline ArmConfig lookAtTable(const ArmTestScene& scene) {
  return Eigen::Map<const ArmConfig>(scene.look_at_table_rad.data());
}
/// The cup pose pointing straight down at p_W.
inline Eigen::Isometry3d cupDownAt(const Eigen::Vector3d& p_W) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X.translation() = p_W;
  return X;
}
/// IK (free rotation about the cup axis) for the cup pointing down at p_W, valid under `check`.
inline IkResult solveCupDown(const CollisionModel& model, const Eigen::Vector3d& p_W,
                             const ArmConfig& q_ref, const CheckOptions& check = {}) {
  IkOptions options;
  options.free_axis_rotation = true;
  return model.kinematics().solveIk(model.X_WB().inverse() * cupDownAt(p_W), q_ref, options,
                                    [&](const ArmConfig& q) { return model.isValid(q, check); });
}

}  // namespace evb::planning::testing
