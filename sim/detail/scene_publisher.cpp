// Keeping the published SceneGeometry in step with the world, bumping versions only on change.
#include "sim/detail/scene_publisher.h"

#include <algorithm>
#include <utility>

namespace evb::sim::detail {

void ScenePublisher::build(const Scenario& scenario, const RobotModel& robot,
                           std::vector<PartRuntime>& parts) {
  scene_.bodies = staticSceneBodies(scenario);
  n_static_ = scene_.bodies.size();
  next_id_ = static_cast<int>(scene_.bodies.size());
  const auto& links = robot.links();
  for (std::size_t k = 0; k < links.size(); ++k) {
    if (links[k].visuals.empty()) continue;
    SceneBody b;
    b.id = next_id_++;
    b.name = links[k].name;
    b.kind = BodyKind::kRobot;
    b.shapes = links[k].visuals;
    b.pose_version = 0;
    robot_scene_link_.push_back(static_cast<int>(k));
    scene_.bodies.push_back(std::move(b));
  }
  for (PartRuntime& p : parts) {
    SceneBody b;
    b.id = next_id_++;
    b.name = p.spec.id;
    b.kind = BodyKind::kPart;
    b.shapes = p.cls->shapes();
    b.X_WB = p.X_WO;
    b.pose_version = 1;
    p.scene_index = static_cast<int>(scene_.bodies.size());
    scene_.bodies.push_back(std::move(b));
  }
  scene_.structure_version = 1;
}

void ScenePublisher::addObstacle(const std::string& name, std::vector<Shape> shapes,
                                 const Eigen::Isometry3d& X_WB) {
  SceneBody b;
  b.id = next_id_++;
  b.name = name;
  b.kind = BodyKind::kObstacle;
  b.shapes = std::move(shapes);
  b.X_WB = X_WB;
  b.pose_version = 1;
  scene_.bodies.push_back(b);
  scene_.structure_version++;
}

SceneBody* ScenePublisher::find(const std::string& name) {
  for (auto& b : scene_.bodies) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

void ScenePublisher::moveBody(const std::string& name, const Eigen::Isometry3d& X_WB) {
  if (SceneBody* b = find(name)) {
    b->X_WB = X_WB;
    b->pose_version++;
  }
}

void ScenePublisher::removeBody(const std::string& name, std::vector<PartRuntime>& parts) {
  scene_.bodies.erase(std::remove_if(scene_.bodies.begin(), scene_.bodies.end(),
                                     [&](const SceneBody& b) { return b.name == name; }),
                      scene_.bodies.end());
  for (PartRuntime& p : parts) {  // indices after the erased body moved down
    p.scene_index = -1;
  }
  for (std::size_t k = 0; k < scene_.bodies.size(); ++k) {
    if (scene_.bodies[k].kind != BodyKind::kPart) continue;
    for (PartRuntime& p : parts) {
      if (p.spec.id == scene_.bodies[k].name) p.scene_index = static_cast<int>(k);
    }
  }
  scene_.structure_version++;
}

const SceneGeometry& ScenePublisher::publish(const std::vector<Eigen::Isometry3d>& X_WL,
                                             const std::vector<PartRuntime>& parts, double now_s) {
  for (std::size_t r = 0; r < robot_scene_link_.size(); ++r) {
    SceneBody& b = scene_.bodies[n_static_ + r];
    const Eigen::Isometry3d& Xl = X_WL[robot_scene_link_[r]];
    if (b.pose_version == 0 || !(b.X_WB.matrix() == Xl.matrix())) {
      b.X_WB = Xl;
      b.pose_version++;
    }
  }
  for (const PartRuntime& p : parts) {
    SceneBody& b = scene_.bodies[p.scene_index];
    if (!(b.X_WB.matrix() == p.X_WO.matrix())) {
      b.X_WB = p.X_WO;
      b.pose_version++;
    }
  }
  scene_.time_s = now_s;
  return scene_;
}

}  // namespace evb::sim::detail
