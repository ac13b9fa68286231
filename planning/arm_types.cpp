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
