// Case B's obstacle policy made concrete: decides, from the scenario's seeded policy, whether and
// where an obstacle appears when the robot starts a drive.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "sim/scenario.h"
#include "sim/world.h"

namespace evb::sim {

/// What the robot is starting to do (the skills tell the scheduler).
enum class DriveKind { kToBin, kToOtherSide, kOther };

/// Turns ObstaclePolicy into obstacles. Deterministic: the same seed and the same sequence of calls
/// give the same obstacles. It never touches the World; the caller spawns what it returns.
class ObstacleScheduler {
 public:
  ObstacleScheduler(const ObstaclePolicy& policy, std::uint64_t seed);

  /// Called when the robot starts a drive along `planned_path_W` (x, y points from the robot's
  /// position to the goal). Returns the obstacle to spawn, placed on the path ahead_min..ahead_max
  /// metres of arc length ahead of its start (shifted sideways by up to lateral_max), or nullopt
  /// when the policy is off, the drive kind does not qualify, the draw says no, or the path is
  /// shorter than ahead_min + 0.5 m (the obstacle would sit on the goal).
  std::optional<ObstacleSpec> onDriveStart(DriveKind kind,
                                           const std::vector<Eigen::Vector2d>& planned_path_W);

 private:
  ObstaclePolicy policy_;
  std::mt19937_64 rng_;
};

}  // namespace evb::sim
