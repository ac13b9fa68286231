// The SceneGeometry the sensors' mirrors and the server read: static bodies, robot links with
// visuals, parts and obstacles, each with a pose_version that changes only when the body moved (so
// a mirror recommits only what moved) and a structure_version bumped when bodies come or go.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "sim/detail/world_bodies.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"
#include "sim/types.h"

namespace evb::sim::detail {

class ScenePublisher {
 public:
  /// The initial scene: statics, then the robot links with visuals, then the parts (whose
  /// scene_index it sets).
  void build(const Scenario& scenario, const RobotModel& robot, std::vector<PartRuntime>& parts);
  void addObstacle(const std::string& name, std::vector<Shape> shapes,
                   const Eigen::Isometry3d& X_WB);
  /// Moves the body called name (an obstacle) and bumps its pose_version.
  void moveBody(const std::string& name, const Eigen::Isometry3d& X_WB);
  /// Removes the body called name; the parts' scene_index follow their bodies.
  void removeBody(const std::string& name, std::vector<PartRuntime>& parts);

  /// The scene with the robot links at X_WL and the parts where they are now.
  const SceneGeometry& publish(const std::vector<Eigen::Isometry3d>& X_WL,
                               const std::vector<PartRuntime>& parts, double now_s);

 private:
  SceneBody* find(const std::string& name);

  SceneGeometry scene_;
  std::size_t n_static_ = 0;
  std::vector<int> robot_scene_link_;  // scene body n_static_ + r -> link index
  int next_id_ = 0;                    // scene body ids are never reused
};

}  // namespace evb::sim::detail
