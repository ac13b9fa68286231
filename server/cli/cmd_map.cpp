// `evbsort map --scenario S --out map.yaml`: the occupancy map of a scenario's static scene at
// laser height, ray cast through Embree (sim::OccupancyMapBuilder), written in ROS map_server
// format.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "server/cli/commands.h"
#include "server/cli/scenario_generator.h"
#include "sim/occupancy_map_builder.h"
#include "sim/occupancy_map_io.h"
#include "sim/scenario.h"

namespace evb::server {

void addMapCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  struct Options {
    std::string scenario;
    std::string out = "map.yaml";
    double resolution_m = 0.05;
    double height_m = 0.117;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "map", "Write the occupancy map of a scenario's static scene (map_server PGM + YAML)");
  command
      ->add_option("--scenario", options->scenario,
                   "case_a, case_b, mini, a scenario PATH or gen:S")
      ->required();
  command->add_option("--out", options->out, "YAML file to write; the .pgm goes beside it")
      ->capture_default_str();
  command->add_option("--resolution", options->resolution_m, "Cell size (m)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--height", options->height_m, "Height of the map slice (m), the lasers'")
      ->capture_default_str();
  command->callback([&globals, &action, options] {
    action = [&globals, options]() -> int {
      const std::string path = sim::scenarioPath(
          scenarioFileFor(options->scenario, globals.source_root), globals.source_root);
      const sim::Scenario scenario = sim::loadScenario(path, globals.source_root + "/assets");
      sim::SceneGeometry scene;
      scene.bodies = sim::staticSceneBodies(scenario);
      scene.structure_version = 1;
      sim::OccupancyMapOptions map_options;
      map_options.resolution_m = options->resolution_m;
      map_options.height_m = options->height_m;
      // Space the robot cannot reach from its start (inside bins, outside the walls) is unknown.
      map_options.reachable_from = Eigen::Vector2d(scenario.start_pose.x, scenario.start_pose.y);
      sim::OccupancyGrid grid;
      try {
        grid = sim::OccupancyMapBuilder(map_options).build(scene);
      } catch (const std::invalid_argument&) {
        std::fprintf(stderr,
                     "evbsort map: the start pose is not in free space; no unknown cells\n");
        map_options.reachable_from.reset();
        grid = sim::OccupancyMapBuilder(map_options).build(scene);
      }
      // The folder of --out is made if missing, as a user naming maps/case_a.yaml expects.
      const std::filesystem::path folder = std::filesystem::path(options->out).parent_path();
      if (!folder.empty()) std::filesystem::create_directories(folder);
      sim::saveOccupancyMap(grid, options->out);
      const auto count = [&](int v) {
        return static_cast<long>(std::count(grid.cells.begin(), grid.cells.end(), v));
      };
      std::printf(
          "%s: %d x %d cells of %.3g m, origin (%.3f, %.3f); occupied %ld, free %ld, unknown %ld\n",
          options->out.c_str(), grid.width, grid.height, grid.resolution_m, grid.origin.x,
          grid.origin.y, count(100), count(0), count(-1));
      return 0;
    };
  });
}

}  // namespace evb::server
