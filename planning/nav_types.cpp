// The base's navigation parameters from the robot model; path length.
#include "planning/nav_types.h"

namespace evb::planning {

NavRobotParams navRobotParams(const sim::RobotModel& robot) {
  NavRobotParams p;
  p.limits = robot.baseLimits();
  p.footprint.length_m = robot.footprint_m().x();
  p.footprint.width_m = robot.footprint_m().y();
  return p;
}

double pathLength(const Path2& path) {
  double s = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    s += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
  }
  return s;
}

}  // namespace evb::planning
