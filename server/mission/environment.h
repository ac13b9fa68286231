// The world around the robot that is not the robot: in case B, people and carts that step into
// its path. The run owns it; the robot only ever sees it through its lasers.
#pragma once

#include <cstdint>

#include "planning/nav_types.h"
#include "sim/obstacle_scheduler.h"

namespace evb::sim {
class World;
}

namespace evb::mission {

/// Answers the start of each drive (to a bin, or across to the other side of the table) with an
/// obstacle on its planned path, as the scenario's seeded policy says.
class Environment {
 public:
  Environment(sim::World& world, std::uint64_t seed);

  /// A drive from `from` to `goal` along `path` has just been planned.
  void onDrivePlanned(const sim::Pose2& goal, const sim::Pose2& from, const planning::Path2& path);

 private:
  sim::World& world_;
  sim::ObstacleScheduler scheduler_;
};

}  // namespace evb::mission
