// The static scene of a scenario for the map view: the occupancy map (built the way the robot
// builds its navigation map), the bins, the tray and the static bodies.
#include <cmath>

#include "server/api/api.h"
#include "sim/occupancy_map_builder.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

using nlohmann::json;

double round3(double value) { return std::round(value * 1000.0) / 1000.0; }

std::shared_ptr<const SceneView> buildSceneView(const std::string& source_root,
                                                const std::string& name) {
  const sim::Scenario scenario =
      sim::loadScenario(sim::scenarioPath(name, source_root), source_root + "/assets");
  sim::SceneGeometry scene;
  scene.bodies = sim::staticSceneBodies(scenario);
  sim::OccupancyMapOptions options;
  options.reachable_from = Eigen::Vector2d(scenario.start_pose.x, scenario.start_pose.y);
  const sim::OccupancyGrid grid = sim::OccupancyMapBuilder(options).build(scene);

  auto view = std::make_shared<SceneView>();
  view->map_png = occupancyPng(grid);
  json bins = json::array();
  for (const sim::BinSpec& bin : scenario.bins) {
    bins.push_back({{"id", bin.id},
                    {"class", std::string(sim::toString(bin.part_class))},
                    {"pose", pose2Json(bin.pose)},
                    {"size_x_m", round3(bin.size_m.x())},
                    {"size_y_m", round3(bin.size_m.y())}});
  }
  json bodies = json::array();
  for (const sim::StaticBodySpec& body : scenario.static_bodies) {
    for (const sim::StaticBox& box : body.boxes) {
      bodies.push_back({{"name", body.name},
                        {"pose", pose2Json({box.center_m.x(), box.center_m.y(), box.yaw_rad})},
                        {"size_x_m", round3(box.size_m.x())},
                        {"size_y_m", round3(box.size_m.y())}});
    }
  }
  view->info = {
      {"scenario", scenario.name},
      {"map",
       {{"resolution_m", grid.resolution_m},
        {"width", grid.width},
        {"height", grid.height},
        {"origin", pose2Json(grid.origin)}}},
      {"bins", bins},
      {"tray",
       {{"center", {round3(scenario.tray.center_m.x()), round3(scenario.tray.center_m.y())}},
        {"size_m",
         {round3(scenario.tray.outer_size_m.x()), round3(scenario.tray.outer_size_m.y())}}}},
      {"static_bodies", bodies},
      {"start_pose", pose2Json(scenario.start_pose)}};
  return view;
}

}  // namespace

std::shared_ptr<const SceneView> sceneView(ApiContext& context, const std::string& scenario) {
  {
    std::lock_guard lock(context.scenes_mutex);
    auto found = context.scenes.find(scenario);
    if (found != context.scenes.end()) return found->second;
  }
  // Built outside the lock (ray casting takes a moment); two first requests may both build it.
  std::shared_ptr<const SceneView> view = buildSceneView(context.source_root, scenario);
  std::lock_guard lock(context.scenes_mutex);
  return context.scenes.emplace(scenario, view).first->second;
}

}  // namespace evb::server
