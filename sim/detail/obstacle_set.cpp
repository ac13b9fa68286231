// The obstacles' bookkeeping: colliders, footprint poses and bounds, lifetimes.
#include "sim/detail/obstacle_set.h"

#include <stdexcept>
#include <string>

#include "sim/detail/world_bodies.h"

namespace evb::sim::detail {

std::vector<Shape> obstacleShapes(const ObstacleShapeSpec& spec) {
  Shape s;
  s.X_BS = Eigen::Isometry3d::Identity();
  s.X_BS.translation() = Eigen::Vector3d(0, 0, 0.5 * spec.size_m.z());
  s.color = Rgb{0.9f, 0.75f, 0.1f};
  if (spec.kind == ObstacleShapeSpec::Kind::kBox) {
    s.kind = Shape::Kind::kBox;
    s.half_extents_m = 0.5 * spec.size_m;
  } else {
    s.kind = Shape::Kind::kCylinder;
    s.radius_m = 0.5 * spec.size_m.x();
    s.length_m = spec.size_m.z();
  }
  return {s};
}

const ObstacleRuntime& ObstacleSet::spawn(const ObstacleSpec& spec, double now_s) {
  ObstacleRuntime o;
  o.state.id = next_id_++;
  o.state.name = "obstacle_" + std::to_string(o.state.id);
  o.state.spec = spec;
  o.state.spawn_time_s = now_s;
  o.collider = Collider::fromShapes(obstacleShapes(spec.shape), kSampleSpacing_m);
  o.X_WB = planarPose(spec.pose.x, spec.pose.y, spec.pose.yaw);
  o.aabb = o.collider.aabbInWorld(o.X_WB, 0.0);
  obstacles_.push_back(std::move(o));
  return obstacles_.back();
}

const ObstacleRuntime& ObstacleSet::move(int id, const Pose2& pose) {
  ObstacleRuntime* o = nullptr;
  for (auto& candidate : obstacles_) {
    if (candidate.state.id == id) {
      o = &candidate;
      break;
    }
  }
  if (!o) throw std::out_of_range("World::moveObstacle: no obstacle " + std::to_string(id));
  o->state.spec.pose = pose;
  o->X_WB = planarPose(pose.x, pose.y, pose.yaw);
  o->aabb = o->collider.aabbInWorld(o->X_WB, 0.0);
  return *o;
}

const ObstacleRuntime* ObstacleSet::find(int id) const {
  for (const auto& o : obstacles_) {
    if (o.state.id == id) return &o;
  }
  return nullptr;
}

void ObstacleSet::erase(int id) {
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    if (obstacles_[i].state.id != id) continue;
    obstacles_.erase(obstacles_.begin() + static_cast<long>(i));
    return;
  }
}

std::vector<int> ObstacleSet::expired(double now_s) const {
  std::vector<int> ids;
  for (const ObstacleRuntime& ob : obstacles_) {
    const ObstacleState& o = ob.state;
    if (o.spec.lifetime_s > 0.0 && now_s >= o.spawn_time_s + o.spec.lifetime_s) ids.push_back(o.id);
  }
  return ids;
}

std::vector<ObstacleState> ObstacleSet::states() const {
  std::vector<ObstacleState> out;
  for (const auto& o : obstacles_) out.push_back(o.state);
  return out;
}

}  // namespace evb::sim::detail
