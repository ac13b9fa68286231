// The static scene of a scenario for the map view (the occupancy map, built the way the robot
// builds its navigation map, the bins, the tray and the static bodies) and for the 3D view (the
// same bodies the camera renders, with their shapes, and the part classes' shapes).
#include <cmath>

#include "server/api/api.h"
#include "sim/occupancy_map_builder.h"
#include "sim/part_catalog.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

using nlohmann::json;

double round3(double value) { return std::round(value * 1000.0) / 1000.0; }

json colorJson(const sim::Rgb& color) {
  return {round3(color.r), round3(color.g), round3(color.b)};
}

// One shape in its body's frame: box (full size), cylinder (radius, length along z) or mesh
// (vertices and counter-clockwise triangles), each with its pose X_BS and colour.
json shapeJson(const sim::Shape& shape) {
  json out{{"X_BS", poseJson(shape.X_BS)}, {"color", colorJson(shape.color)}};
  switch (shape.kind) {
    case sim::Shape::Kind::kBox:
      out["kind"] = "box";
      out["size_m"] = {round3(2 * shape.half_extents_m.x()), round3(2 * shape.half_extents_m.y()),
                       round3(2 * shape.half_extents_m.z())};
      break;
    case sim::Shape::Kind::kCylinder:
      out["kind"] = "cylinder";
      out["radius_m"] = round3(shape.radius_m);
      out["length_m"] = round3(shape.length_m);
      break;
    case sim::Shape::Kind::kMesh: {
      out["kind"] = "mesh";
      json vertices = json::array();
      json triangles = json::array();
      if (shape.mesh) {
        for (const Eigen::Vector3f& v : shape.mesh->vertices) {
          vertices.push_back({round3(v.x()), round3(v.y()), round3(v.z())});
        }
        for (const Eigen::Vector3i& t : shape.mesh->triangles) {
          triangles.push_back({t.x(), t.y(), t.z()});
        }
      }
      out["vertices"] = vertices;
      out["triangles"] = triangles;
      break;
    }
  }
  return out;
}

// What the 3D view draws that does not move: the static bodies exactly as the sensors see them
// (floor, walls, table, tray, KR500s and other static bodies, bins), and per part class its
// shapes in the object frame O (the parts' poses come with each state).
json scene3dJson(const sim::Scenario& scenario, const std::vector<sim::SceneBody>& bodies) {
  json static_bodies = json::array();
  for (const sim::SceneBody& body : bodies) {
    json shapes = json::array();
    for (const sim::Shape& shape : body.shapes) shapes.push_back(shapeJson(shape));
    static_bodies.push_back(
        {{"name", body.name}, {"X_WB", poseJson(body.X_WB)}, {"shapes", shapes}});
  }
  const sim::PartCatalog catalog = sim::PartCatalog::load(scenario.catalog_file);
  json part_classes = json::object();
  for (sim::PartClass part_class : sim::kAllPartClasses) {
    json shapes = json::array();
    for (const sim::Shape& shape : catalog.at(part_class).shapes())
      shapes.push_back(shapeJson(shape));
    part_classes[std::string(sim::toString(part_class))] = {{"shapes", shapes}};
  }
  return {{"scenario", scenario.name},
          {"workspace",
           {{"min", {round3(scenario.workspace_min_m.x()), round3(scenario.workspace_min_m.y())}},
            {"max", {round3(scenario.workspace_max_m.x()), round3(scenario.workspace_max_m.y())}}}},
          {"bodies", static_bodies},
          {"part_classes", part_classes},
          {"start_pose", pose2Json(scenario.start_pose)}};
}

std::shared_ptr<const SceneView> buildSceneView(const std::string& source_root,
                                                const std::string& name) {
  const sim::Scenario scenario =
      sim::loadScenario(sim::scenarioPath(name, source_root), source_root + "/assets");
  sim::SceneGeometry scene;
  scene.bodies = sim::staticSceneBodies(scenario);
  auto view = std::make_shared<SceneView>();
  view->scene3d = scene3dJson(scenario, scene.bodies);
  sim::OccupancyMapOptions options;
  options.reachable_from = Eigen::Vector2d(scenario.start_pose.x, scenario.start_pose.y);
  const sim::OccupancyGrid grid = sim::OccupancyMapBuilder(options).build(scene);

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
