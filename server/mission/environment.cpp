// Case B's obstacles, spawned as the drives start.
#include "server/mission/environment.h"

#include <cmath>

#include "server/mission/mission_log.h"
#include "sim/world.h"

namespace evb::mission {

Environment::Environment(sim::World& world, std::uint64_t seed)
    : world_(world), scheduler_(world.scenario().obstacle_policy, seed) {}

void Environment::onDrivePlanned(const sim::Pose2& goal, const sim::Pose2& from,
                                 const planning::Path2& path) {
  const sim::Scenario& scenario = world_.scenario();
  sim::DriveKind kind = sim::DriveKind::kOther;
  for (const sim::BinSpec& bin : scenario.bins) {
    const auto place = scenario.basePose(bin.place_pose_id);
    if (place && std::hypot(place->x - goal.x, place->y - goal.y) < 0.05) {
      kind = sim::DriveKind::kToBin;
    }
  }
  if (kind == sim::DriveKind::kOther && (goal.y > 0.0) != (from.y > 0.0)) {
    kind = sim::DriveKind::kToOtherSide;
  }
  std::vector<Eigen::Vector2d> path_xy;
  for (const sim::Pose2& p : path) path_xy.emplace_back(p.x, p.y);
  if (const auto obstacle = scheduler_.onDriveStart(kind, path_xy)) {
    const int id = world_.spawnObstacle(*obstacle);
    missionLog()->debug("t={:.1f}s: obstacle {} appears at ({:.2f}, {:.2f}) on the way",
                        world_.time(), id, obstacle->pose.x, obstacle->pose.y);
  }
}

}  // namespace evb::mission
