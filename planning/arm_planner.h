// Joint-space motion planning for the arm (OMPL behind a pimpl): RRTConnect or RRT with the FCL
// collision model, optional orientation constraint on the cup axis, and straight Cartesian lines.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "planning/arm_types.h"
#include "planning/collision_model.h"

namespace evb::planning {

enum class PlannerType { kRrtConnect, kRrt };

/// How an orientation constraint is enforced: OMPL's ProjectedStateSpace (the cup axis stays on
/// the reference axis to within the projection tolerance), or the paper's workaround of narrowing
/// joint 5's range (no guarantee; offered for comparison).
enum class OrientationMode { kProjected, kJoint5Limit };

/// Keeps the tool's z axis (cup axis) within tolerance_rad of axis_B (base frame; the base never
/// tilts, so base and world vertical agree) along the whole path.
struct OrientationConstraint {
  Eigen::Vector3d axis_B = -Eigen::Vector3d::UnitZ();
  double tolerance_rad = 5.0 * M_PI / 180.0;
  OrientationMode mode = OrientationMode::kProjected;
};

/// One point-to-point planning problem.
struct ArmPlanRequest {
  ArmConfig start = ArmConfig::Zero();
  ArmConfig goal = ArmConfig::Zero();
  PlannerType planner = PlannerType::kRrtConnect;
  // The search stops after this many state and motion checks (deterministic), or at the time
  // limit (a guard) whichever comes first.
  std::uint64_t max_checks = 2500;  // about 1 s on this machine (docs/benchmarks.md)
  double time_limit_s = 5.0;
  std::uint64_t seed = 1;
  CheckOptions check;
  /// Largest motion (m) of any robot point between two collision checks; 0 = the model's margin,
  /// so that a checked path with margin m is free of contact in between.
  double max_step_m = 0.0;
  bool simplify = true;
  std::optional<OrientationConstraint> orientation;
};

/// A planned joint path or the reason there is none. Consecutive waypoints are joined by straight
/// joint-space segments, each checked at max_step_m; constrained paths are dense (delta apart).
struct ArmPlanResult {
  ArmFailure failure = ArmFailure::kNone;
  std::string message;
  std::vector<ArmConfig> path;
  double plan_time_s = 0.0;   // the planner's solve() alone
  double total_time_s = 0.0;  // including checks, simplification and densification
  double max_tilt_rad = 0.0;  // constrained requests: largest tilt along the dense path
  bool ok() const { return failure == ArmFailure::kNone; }
};

/// A straight-line tool motion from the tool pose at `start` to X_BE_goal (position lerp,
/// orientation slerp). `contact_at_goal` / `contact_at_start`: within contact_zone_m of that end,
/// `contact_check` replaces `check` (e.g. ignoring the grasped part, no margin).
struct CartesianRequest {
  ArmConfig start = ArmConfig::Zero();
  Eigen::Isometry3d X_BE_goal = Eigen::Isometry3d::Identity();
  double step_m = 0.005;
  double max_joint_step_rad = 0.1;  // larger jumps between steps mean a branch switch: fail
  CheckOptions check;
  CheckOptions contact_check;
  bool contact_at_start = false;
  bool contact_at_goal = false;
  double contact_zone_m = 0.03;
  /// On a blocked line, keep in the result's path the valid part from the start (the failure is
  /// still reported): how far a line gets is an answer of its own (e.g. how low into a bin).
  bool keep_valid_prefix = false;
};

/// Plans arm motions on a CollisionModel (held by reference; it must outlive the planner and keep
/// its base pose, scene and held part while a query runs). Deterministic for a given seed when
/// the planner finishes inside its time limit. Not thread-safe (the model is not).
class ArmPlanner {
 public:
  explicit ArmPlanner(const CollisionModel& model);
  ~ArmPlanner();

  ArmPlanResult plan(const ArmPlanRequest& request) const;
  ArmPlanResult planCartesian(const CartesianRequest& request) const;

  /// True if the straight joint segment a -> b is valid, checked every max_step_m of robot motion.
  bool isSegmentValid(const ArmConfig& a, const ArmConfig& b, const CheckOptions& check,
                      double max_step_m) const;
  /// Number of collision checks isSegmentValid makes for a -> b.
  int segmentSteps(const ArmConfig& a, const ArmConfig& b, double max_step_m) const;
  /// Largest angle between the tool axis and axis_B along the path, sampled every sample_rad
  /// (largest joint change) on the straight segments.
  double maxTilt(const std::vector<ArmConfig>& path, const Eigen::Vector3d& axis_B,
                 double sample_rad = 0.005) const;

  const CollisionModel& model() const { return model_; }
  /// Counts one motion check against the current search's budget (motion validators call it).
  void countCheck() const { ++checks_; }

 private:
  const CollisionModel& model_;
  mutable std::uint64_t checks_ = 0;  // state and motion checks made, ever (budgets diff it)
};

}  // namespace evb::planning
