// Plain value types shared by the navigation stack (costmap, A*, elastic band, tracker, AMCL,
// navigator): base footprint and limits, body-frame velocity commands, planar paths.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "sim/robot_model.h"
#include "sim/types.h"

namespace evb::planning {

using sim::BaseLimits;
using sim::BaseTwist;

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

/// The base's limits and footprint as the loaded robot model gives them.
NavRobotParams navRobotParams(const sim::RobotModel& robot);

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
