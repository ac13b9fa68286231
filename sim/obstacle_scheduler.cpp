// Case B's seeded obstacle placement on the robot's planned path.
#include "sim/obstacle_scheduler.h"

#include <cmath>

namespace evb::sim {

ObstacleScheduler::ObstacleScheduler(const ObstaclePolicy& policy, std::uint64_t seed)
    : policy_(policy), rng_(seed ^ 0x0b57ac1e5eedULL) {}

std::optional<ObstacleSpec> ObstacleScheduler::onDriveStart(
    DriveKind kind, const std::vector<Eigen::Vector2d>& path) {
  if (!policy_.enabled || policy_.shapes.empty()) return std::nullopt;
  if (kind == DriveKind::kOther) return std::nullopt;
  if (kind == DriveKind::kToBin && !policy_.on_drive_to_bin) return std::nullopt;
  if (kind == DriveKind::kToOtherSide && !policy_.on_drive_to_other_side) return std::nullopt;
  // Always draw the same number of values per qualifying call, so one decision never shifts the
  // random sequence of the next.
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  double draw = u01(rng_), along = u01(rng_), side = u01(rng_), pick = u01(rng_);
  if (draw >= policy_.probability || path.size() < 2) return std::nullopt;
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  if (length < policy_.ahead_min_m + 0.5) return std::nullopt;
  double hi = std::min(policy_.ahead_max_m, length - 0.5);
  double s = policy_.ahead_min_m + along * std::max(0.0, hi - policy_.ahead_min_m);
  Eigen::Vector2d p = path.back(), dir(1, 0);
  double acc = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    double seg = (path[i] - path[i - 1]).norm();
    if (seg <= 0.0) continue;
    if (acc + seg >= s) {
      dir = (path[i] - path[i - 1]) / seg;
      p = path[i - 1] + dir * (s - acc);
      break;
    }
    acc += seg;
  }
  Eigen::Vector2d normal(-dir.y(), dir.x());
  p += normal * (2.0 * side - 1.0) * policy_.lateral_max_m;
  std::size_t k =
      std::min(policy_.shapes.size() - 1, static_cast<std::size_t>(pick * policy_.shapes.size()));
  ObstacleSpec spec;
  spec.shape = policy_.shapes[k];
  spec.pose = Pose2{p.x(), p.y(), std::atan2(dir.y(), dir.x())};
  spec.lifetime_s = policy_.lifetime_s;
  return spec;
}

}  // namespace evb::sim
