// Read-only queries over a sim::OccupancyGrid (map_server convention): cell/world conversion,
// occupancy tests and the Euclidean distance to the nearest occupied cell.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sim/types.h"

namespace evb::planning {

/// Integer cell index (ix along +x, iy along +y).
struct Cell {
  int ix = 0;
  int iy = 0;
  bool operator==(const Cell&) const = default;
};

/// A static occupancy map. Guarantees: cells are never modified after construction, and the
/// distance field (to the nearest occupied or unknown cell centre, metres) is computed once.
/// The grid's origin yaw must be 0 (map_server maps here are axis-aligned).
class OccupancyMap {
 public:
  /// Throws PlanningError if the grid is empty, has a size mismatch or a rotated origin.
  explicit OccupancyMap(sim::OccupancyGrid grid, bool unknown_is_occupied = true);

  const sim::OccupancyGrid& grid() const { return grid_; }
  int width() const { return grid_.width; }
  int height() const { return grid_.height; }
  double resolution() const { return grid_.resolution_m; }
  double originX() const { return grid_.origin.x; }
  double originY() const { return grid_.origin.y; }

  bool inBounds(int ix, int iy) const {
    return ix >= 0 && iy >= 0 && ix < width() && iy < height();
  }
  /// Cell containing world point (x, y); may be out of bounds.
  Cell worldToCell(double x, double y) const;
  /// World coordinates of a cell's centre.
  Eigen::Vector2d cellCenter(int ix, int iy) const;
  /// True for cells >= 50 (occupied) and, if configured, for unknown cells; out of bounds: true.
  bool occupied(int ix, int iy) const;
  /// Distance (m) from the cell centre to the nearest occupied cell centre (0 inside obstacles).
  float distance(int ix, int iy) const;
  /// Bilinear distance at a world point (m); 0 out of bounds.
  double distanceAt(double x, double y) const;
  const std::vector<float>& distanceField() const { return distance_m_; }

 private:
  sim::OccupancyGrid grid_;
  std::vector<std::uint8_t> occupied_;
  std::vector<float> distance_m_;
};

/// Euclidean distance (in cells) from every cell to the nearest cell with obstacle[i] != 0; exact
/// (OpenCV's precise L2 transform). Cells are row-major, width * height.
std::vector<float> distanceTransformCells(const std::vector<std::uint8_t>& obstacle, int width,
                                          int height);

/// Bilinear interpolation of a row-major float grid at fractional cell coordinates (cx, cy)
/// measured in cells from cell (0, 0)'s centre; clamps to the border.
double bilinear(const std::vector<float>& grid, int width, int height, double cx, double cy);

}  // namespace evb::planning
