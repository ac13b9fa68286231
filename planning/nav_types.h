// Plain value types shared by the navigation stack (costmap, A*, elastic band, tracker, AMCL,
// navigator): base footprint and limits, body-frame velocity commands, planar paths.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::planning {

/// A body-frame velocity command of the holonomic base: vx forward, vy left (m/s), wz (rad/s).
struct BaseTwist {
  double vx = 0.0;
  double vy = 0.0;
  double wz = 0.0;
};

/// Speed and acceleration limits of the base (defaults: assets/robot/kmr_iiwa.json).
struct BaseLimits {
  double max_linear_speed_mps = 0.9;
  double max_angular_speed_radps = 0.4;
  double max_linear_accel_mps2 = 2.0;
  double max_angular_accel_radps2 = 1.5;
};

/// The base's rectangular footprint centred on base_link, x along the length.
struct Footprint {
  double length_m = 1.08;
  double width_m = 0.63;
  double inscribedRadius() const { return 0.5 * std::min(length_m, width_m); }
  double circumscribedRadius() const { return 0.5 * std::hypot(length_m, width_m); }
};

/// The navigation-relevant part of the robot description.
struct NavRobotParams {
  BaseLimits limits;
  Footprint footprint;
};

/// Reads the "base" object of assets/robot/kmr_iiwa.json; throws PlanningError naming the file and
/// the JSON path of a missing or malformed field.
NavRobotParams loadNavRobotParams(const std::string& json_path);

/// A planar path in W: poses (x, y, yaw) in driving order.
using Path2 = std::vector<sim::Pose2>;

/// Wraps an angle to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

/// Arc length of a path's (x, y) polyline.
double pathLength(const Path2& path);

}  // namespace evb::planning
