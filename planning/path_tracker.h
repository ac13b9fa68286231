// Holonomic path tracking: turns the elastic band into body-frame (vx, vy, wz) commands within the
// base's speed and acceleration limits, slowing near obstacles and stopping at the goal.
#pragma once

#include "planning/nav_types.h"

namespace evb::planning {

struct PathTrackerConfig {
  BaseLimits limits;
  double xy_tolerance_m = 0.05;
  double yaw_tolerance_rad = 3.0 * M_PI / 180.0;
  double lookahead_m = 0.4;      // carrot distance along the band
  double yaw_lookahead_m = 0.2;  // yaw reference this far ahead: close, so the base turns where
                                 // the plan found that yaw collision-free
  double tight_yaw_error_rad = 0.15;  // in tight spaces translation fades out at this yaw error
  double tight_lookahead_m = 0.2;  // carrot distance where clearance is tight (less corner cutting)
  double final_approach_m = 0.4;   // closer than this to the goal the carrot is the goal itself
  // Slopes of the braking profiles at the goal (path_tracker.cpp). The speed was the least of
  // sqrt(2 a d) and 1.2 d: the base crept over the last 75 cm for ~2.8 s of every stop.
  double position_gain = 4.0;      // 1/s
  double yaw_gain = 3.0;           // 1/s
  double decel_fraction = 0.6;     // plan stops with this fraction of the acceleration limits
  double slow_clearance_m = 0.35;  // footprint clearance below which the speed scales down
  double stop_clearance_m = 0.03;  // ... down to min_slow_factor at this clearance
  double min_slow_factor = 0.3;
  double settle_speed_mps = 0.03;  // "stopped" at the goal below this speed
};

/// What the tracker says each tick.
struct TrackerOutput {
  BaseTwist cmd;              // body frame, within the limits and the acceleration bounds
  bool goal_reached = false;  // within tolerance and (nearly) stopped
  double distance_to_goal_m = 0.0;
  double yaw_error_rad = 0.0;
};

/// Pure-pursuit-like holonomic controller. Guarantees: |(vx, vy)| <= max linear speed,
/// |wz| <= max angular speed, and the command changes by at most accel * dt per call.
class PathTracker {
 public:
  explicit PathTracker(PathTrackerConfig config = {});
  const PathTrackerConfig& config() const { return config_; }
  /// Forgets the previous command (e.g. a new goal from standstill).
  void reset(const BaseTwist& current = {});
  /// band: poses from the robot to the goal (the last is the goal); robot: pose estimate;
  /// clearance_m: footprint clearance to obstacles; dt_s: time since the previous call.
  TrackerOutput compute(const Path2& band, const sim::Pose2& robot, double clearance_m,
                        double dt_s);
  /// A command decelerating to standstill within the limits.
  BaseTwist stop(double dt_s);
  const BaseTwist& lastCommand() const { return last_; }
  /// Clamps a desired command to the speed limits and to accel * dt from the last command, and
  /// makes it the last command.
  BaseTwist applyLimits(const BaseTwist& desired, double dt_s);

 private:
  PathTrackerConfig config_;
  BaseTwist last_;
};

}  // namespace evb::planning
