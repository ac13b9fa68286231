// An occupancy map of an open floor for tests of the robot's pieces: no scenario, no World.
#pragma once

#include <memory>

#include "planning/occupancy_map.h"
#include "sim/types.h"

namespace evb::mission::testing {

/// A free square floor of `side_m` centred on the origin, `resolution_m` cells; with `walls`, its
/// border cells are occupied.
inline std::shared_ptr<const planning::OccupancyMap> openFloor(double side_m, double resolution_m,
                                                               bool walls) {
  sim::OccupancyGrid grid;
  grid.resolution_m = resolution_m;
  grid.width = grid.height = static_cast<int>(side_m / resolution_m + 0.5);
  grid.origin = {-0.5 * side_m, -0.5 * side_m, 0.0};
  grid.cells.assign(static_cast<std::size_t>(grid.width) * grid.height, 0);
  if (walls) {
    for (int i = 0; i < grid.width; ++i) {
      for (int edge : {0, grid.width - 1}) {
        grid.cells[static_cast<std::size_t>(edge) * grid.width + i] = 100;
        grid.cells[static_cast<std::size_t>(i) * grid.width + edge] = 100;
      }
    }
  }
  return std::make_shared<const planning::OccupancyMap>(grid);
}

}  // namespace evb::mission::testing
