// Part sleeping: a part at rest is locked (asleep), so an idle world costs no integration. It wakes
// when something moving comes near it (a robot link, a fast part, an obstacle that spawns, moves or
// goes), and falls asleep again only together with every awake part it touches.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "sim/detail/contact_model.h"
#include "sim/detail/world_bodies.h"
#include "sim/world.h"

namespace evb::sim::detail {

/// Wakes every sleeping part whose bounds touch region.
void wakeAround(PartSet& set, const Eigen::AlignedBox3d& region);

class PartSleep {
 public:
  /// Takes the sleep thresholds of options.
  explicit PartSleep(const WorldOptions& options) : options_(options) {}

  /// Wakes the sleeping parts near a mover: the robot's links (while robot_moving; at X_WL), the
  /// held part and any awake part whose averaged speed is above the sleep thresholds.
  void wakeNearMovers(PartSet& set, const std::vector<std::pair<int, Collider>>& link_colliders,
                      const std::vector<Eigen::Isometry3d>& X_WL, bool robot_moving) const;
  /// After an integrated substep of h_s: updates the free parts' averaged speeds, advances their
  /// rest clocks (running while the averages are below the thresholds) and puts to sleep
  /// the parts that rested long enough (or fell out of the world) with all they touch.
  void sleepAtRest(PartSet& set, double h_s) const;

 private:
  WorldOptions options_;
};

}  // namespace evb::sim::detail
