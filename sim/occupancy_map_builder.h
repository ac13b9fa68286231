// Builds the 2D occupancy map of the static scene at laser height by casting rays through the
// Embree mirror (inside tests by vertical rays, thin walls by horizontal rays along rows/columns).
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "sim/types.h"

namespace evb::sim {

/// How the map is made. Bounds default to the static scene's footprint plus a margin.
struct OccupancyMapOptions {
  double resolution_m = 0.05;
  double height_m = 0.117;   // the lasers' scan plane above the floor
  double margin_m = 0.25;    // free border added around the static scene's bounds
  int samples_per_cell = 2;  // sub-samples per cell side (inside tests and wall rays)
  /// If set, free cells not 4-connected to this point become unknown (-1): the insides of bins,
  /// the space outside the enclosing walls.
  std::optional<Eigen::Vector2d> reachable_from;
  /// Map area (x_min, y_min) .. (x_max, y_max) in W; empty = from the scene.
  std::optional<Eigen::AlignedBox2d> bounds;
};

/// Makes OccupancyGrids (map_server convention, origin yaw 0) from the kStatic bodies of a
/// SceneGeometry. A cell is occupied (100) when the slice z = height_m of some static solid
/// overlaps it (closed, outward-oriented meshes assumed), else free (0), or unknown (-1) if
/// unreachable from `reachable_from`.
class OccupancyMapBuilder {
 public:
  explicit OccupancyMapBuilder(const OccupancyMapOptions& options = {});
  OccupancyGrid build(const SceneGeometry& scene) const;

  const OccupancyMapOptions& options() const { return options_; }

 private:
  OccupancyMapOptions options_;
};

}  // namespace evb::sim
