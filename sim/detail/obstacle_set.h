// The case-B obstacles: kinematic boxes and cylinders standing on the floor, with ids that are
// never reused and optional lifetimes. Bookkeeping only: the World wakes the parts around a change
// and republishes the scene.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "sim/detail/contact_model.h"
#include "sim/world.h"

namespace evb::sim::detail {

/// The shapes of an obstacle in its footprint frame (one box or cylinder standing on z = 0).
std::vector<Shape> obstacleShapes(const ObstacleShapeSpec& spec);

struct ObstacleRuntime {
  ObstacleState state;
  Collider collider;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::AlignedBox3d aabb;
};

class ObstacleSet {
 public:
  /// Adds an obstacle spawned at now_s; the reference is valid until the set changes.
  const ObstacleRuntime& spawn(const ObstacleSpec& spec, double now_s);
  /// Moves obstacle id; throws std::out_of_range for an unknown id.
  const ObstacleRuntime& move(int id, const Pose2& pose);
  const ObstacleRuntime* find(int id) const;
  void erase(int id);
  /// Ids of the obstacles whose lifetime is over at now_s, in spawn order.
  std::vector<int> expired(double now_s) const;

  const std::vector<ObstacleRuntime>& items() const { return obstacles_; }
  std::vector<ObstacleState> states() const;

 private:
  std::vector<ObstacleRuntime> obstacles_;
  int next_id_ = 1;
};

}  // namespace evb::sim::detail
