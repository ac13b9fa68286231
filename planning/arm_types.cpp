// Implementation of the small helpers of arm_types.h.
#include "planning/arm_types.h"

#include <algorithm>
#include <cmath>

namespace evb::planning {

std::string_view toString(ArmFailure failure) {
  switch (failure) {
    case ArmFailure::kNone:
      return "none";
    case ArmFailure::kNoIk:
      return "no_ik";
    case ArmFailure::kStartInCollision:
      return "start_in_collision";
    case ArmFailure::kGoalInCollision:
      return "goal_in_collision";
    case ArmFailure::kNoPlanInTime:
      return "no_plan_in_time";
    case ArmFailure::kConstraintNotSatisfiable:
      return "constraint_not_satisfiable";
    case ArmFailure::kCartesianPathBlocked:
      return "cartesian_path_blocked";
    case ArmFailure::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

ArmConfig JointTrajectory::positionAt(double t_s) const {
  if (times_s.empty()) return ArmConfig::Zero();
  if (t_s <= times_s.front()) return positions.front();
  if (t_s >= times_s.back()) return positions.back();
  const auto it = std::upper_bound(times_s.begin(), times_s.end(), t_s);
  const std::size_t i = static_cast<std::size_t>(it - times_s.begin()) - 1;
  const double h = times_s[i + 1] - times_s[i];
  if (h <= 0.0) return positions[i + 1];
  const double s = (t_s - times_s[i]) / h;
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * positions[i] + (s3 - 2 * s2 + s) * h * velocities[i] +
         (-2 * s3 + 3 * s2) * positions[i + 1] + (s3 - s2) * h * velocities[i + 1];
}

double boundingRadius(const sim::Shape& shape) {
  switch (shape.kind) {
    case sim::Shape::Kind::kBox:
      return shape.half_extents_m.norm();
    case sim::Shape::Kind::kCylinder:
      return std::hypot(shape.radius_m, 0.5 * shape.length_m);
    case sim::Shape::Kind::kMesh: {
      double r = 0.0;
      if (shape.mesh)
        for (const auto& v : shape.mesh->vertices) r = std::max(r, v.cast<double>().norm());
      return r;
    }
  }
  return 0.0;
}

}  // namespace evb::planning
