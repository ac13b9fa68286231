// Time parameterisation of joint paths: corners blended with bounded deviation, then the fastest
// velocity profile along the path within the joint velocity and acceleration limits.
#pragma once

#include <vector>

#include "planning/arm_types.h"

namespace evb::planning {

struct TimingOptions {
  double sample_dt_s = 0.01;     // output sampling period (the control tick)
  double max_blend_rad = 0.05;   // corner blend reach along each segment (0: stop at corners)
  double path_step_rad = 0.002;  // grid along the path for the velocity profile
  double velocity_scale = 1.0;   // fraction of the limits to use (0, 1]
  double acceleration_scale = 1.0;
};

/// Turns a waypoint path into a JointTrajectory that starts and ends at rest and never exceeds
/// the velocity or acceleration limits (scaled). With max_blend_rad > 0 the trajectory cuts each
/// corner inside a quadratic blend that starts at most max_blend_rad (joint-space length) before
/// it; with 0 it follows the straight segments exactly and stops at every waypoint.
class TrajectoryTiming {
 public:
  explicit TrajectoryTiming(ArmLimits limits) : limits_(std::move(limits)) {}

  JointTrajectory time(const std::vector<ArmConfig>& path, const TimingOptions& options = {}) const;
  /// The geometric path the trajectory follows (straight segments and blends), sampled every
  /// step_rad, for collision checking before execution.
  std::vector<ArmConfig> blendedPath(const std::vector<ArmConfig>& path, double max_blend_rad,
                                     double step_rad) const;
  const ArmLimits& limits() const { return limits_; }

 private:
  ArmLimits limits_;
};

}  // namespace evb::planning
