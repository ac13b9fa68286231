// The navigation costmap: a static layer from the occupancy map, an obstacle layer marked and
// cleared by ray tracing the two laser scans, and an inflation layer for path cost.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "planning/nav_types.h"
#include "planning/occupancy_map.h"
#include "sim/types.h"

namespace evb::planning {

struct CostmapConfig {
  Footprint footprint;
  double inflation_radius_m = 1.0;  // cost reaches 0 this far from a lethal cell
  double cost_scaling_per_m = 4.0;  // exponential decay of the cost beyond the inscribed radius
  double obstacle_range_m = 6.0;    // laser hits farther than this are not marked
  double raytrace_range_m = 8.0;    // free space is cleared along each beam up to this range
  // A hit this close to a static obstacle is that obstacle seen with a slightly wrong pose
  // estimate: marking it would only thicken the walls.
  double static_ignore_m = 0.10;
  // The rectangle is grown by this much for the footprint test: a lethal cell's square can touch
  // the rectangle with its centre up to half a diagonal (0.71 cell) outside it.
  // Planning uses 0.06 m so that tracking errors of a few centimetres stay collision-free.
  double footprint_padding_m = 0.06;
};

/// Costs per cell on the static map's grid: 0 free .. 252 inflated, 253 inscribed (the robot's
/// centre there always collides), 254 lethal. Guarantees: cost(), distance() and the footprint test
/// always reflect the static layer plus the current obstacle layer (re-inflated on every update).
class Costmap {
 public:
  static constexpr std::uint8_t kFree = 0;
  static constexpr std::uint8_t kMaxInflated = 252;
  static constexpr std::uint8_t kInscribed = 253;
  static constexpr std::uint8_t kLethal = 254;

  explicit Costmap(std::shared_ptr<const OccupancyMap> static_map, CostmapConfig config = {});

  /// Marks laser hits and clears free space along every beam, for the base at X_WB (the pose
  /// estimate), then re-inflates if the obstacle layer changed. Scans carry their mounting pose
  /// X_BL.
  void updateFromScans(const sim::Pose2& X_WB, std::span<const sim::LaserScan> scans);
  /// Marks one obstacle point (W) in the obstacle layer (tests, external detections); call
  /// refresh() afterwards.
  void markObstacle(double x, double y);
  void clearObstacleLayer();
  /// Recovery: forgets laser marks farther than radius_m from (x, y) (they may be stale: an
  /// obstacle that left where no beam has looked since), then refreshes.
  void clearObstaclesFartherThan(double x, double y, double radius_m);
  /// Forgets laser marks within radius_m of (x, y), then refreshes.
  void clearObstaclesNear(double x, double y, double radius_m);
  /// Recomputes distances and costs from both layers.
  void refresh();

  const CostmapConfig& config() const { return config_; }
  const OccupancyMap& staticMap() const { return *static_map_; }
  int width() const { return static_map_->width(); }
  int height() const { return static_map_->height(); }
  double resolution() const { return static_map_->resolution(); }
  bool inBounds(int ix, int iy) const { return static_map_->inBounds(ix, iy); }
  Cell worldToCell(double x, double y) const { return static_map_->worldToCell(x, y); }
  Eigen::Vector2d cellCenter(int ix, int iy) const { return static_map_->cellCenter(ix, iy); }

  std::uint8_t cost(int ix, int iy) const;
  std::uint8_t costAt(double x, double y) const;
  bool lethal(int ix, int iy) const { return cost(ix, iy) == kLethal; }
  /// True if the cell is lethal in the static layer alone.
  bool staticLethal(int ix, int iy) const { return static_map_->occupied(ix, iy); }
  bool obstacleMarked(int ix, int iy) const;
  /// Distance (m) from a cell centre / world point (bilinear) to the nearest lethal cell centre.
  float distance(int ix, int iy) const;
  double distanceAt(double x, double y) const;
  /// Gradient of distanceAt (unit-less, points away from obstacles); zero far from obstacles.
  Eigen::Vector2d distanceGradient(double x, double y) const;
  /// True if a lethal cell's centre lies inside the base's rectangle, grown by footprint_padding_m,
  /// at pose (exact row scan, early answers from the centre's distance); out of the map is lethal.
  bool footprintCollides(const sim::Pose2& pose) const {
    return footprintCollides(pose, config_.footprint_padding_m);
  }
  bool footprintCollides(const sim::Pose2& pose, double padding_m) const;
  /// Approximate distance (m, within ~0.7 cell) from the rectangle to the nearest lethal cell.
  double footprintClearance(const sim::Pose2& pose) const;

  const std::vector<std::uint8_t>& costs() const { return cost_; }
  const std::vector<std::uint8_t>& obstacleLayer() const { return obstacle_; }
  /// Bumped by every refresh(), so consumers can tell the costmap changed.
  std::uint64_t version() const { return version_; }

 private:
  void traceBeam(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool mark_end);
  // Calls visit(ix, iy) for every cell (on the map or off it) whose centre lies inside the base's
  // rectangle at pose, grown by padding_m; stops at the first call that returns true, and says so.
  template <class Visit>
  bool anyCellUnderFootprint(const sim::Pose2& pose, double padding_m, Visit&& visit) const;
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * width() + ix; }

  std::shared_ptr<const OccupancyMap> static_map_;
  CostmapConfig config_;
  std::vector<std::uint8_t> obstacle_;            // 1 = marked by a laser
  std::vector<std::uint8_t> refreshed_obstacle_;  // obstacle_ as the last refresh() saw it
  std::vector<std::uint8_t> cost_;
  std::vector<float> distance_m_;
  std::vector<Eigen::Vector2d> footprint_samples_;  // body frame
  std::uint64_t version_ = 0;
};

}  // namespace evb::planning
