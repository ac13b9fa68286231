// Global planner: 8-connected, cost-aware A* over the costmap for (x, y), shortcut smoothing, then
// a yaw profile for the holonomic base chosen so the real rectangle footprint stays collision-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "planning/costmap.h"
#include "planning/nav_types.h"

namespace evb::planning {

struct AStarConfig {
  double cost_weight = 4.0;        // a cell of cost 252 costs (1 + cost_weight) times its length
  double escape_radius_m = 0.45;   // start/goal may sit in the inscribed zone within this radius
  double sample_spacing_m = 0.05;  // spacing of the returned path's poses
  int yaw_bins = 72;               // yaw resolution of the footprint-feasibility search
  int max_yaw_step_bins = 2;       // largest yaw change between consecutive poses
  double yaw_follow_weight = 0.3;  // pull toward the start->goal yaw interpolation (per rad per m)
  int max_footprint_retries = 4;   // A* reruns after blocking a spot no yaw fits through
  // Yaws whose footprint fits only with less than comfort_padding_m are penalised (per pose), so
  // the base turns in open space and passes obstacles at a yaw with room for tracking errors.
  double comfort_padding_m = 0.15;
  double comfort_weight = 0.3;
};

/// What plan() returns: on success a dense path from start to goal (poses sample_spacing_m apart,
/// first = start, last = goal) whose every pose keeps the footprint out of lethal cells.
struct PlanResult {
  bool ok = false;
  std::string reason;  // "", "start_out_of_map", "goal_out_of_map", "goal_in_collision",
                       // "no_path", "no_feasible_yaw"
  Path2 path;
  double length_m = 0.0;
  int expanded = 0;  // A* node expansions (all attempts)
};

/// 8-connected A* on a Costmap. Guarantees: deterministic; a returned path never puts the
/// rectangle footprint on a lethal cell (checked pose by pose, yaw included). Not thread-safe (it
/// reuses its search buffers between calls).
class AStar {
 public:
  explicit AStar(AStarConfig config = {});
  const AStarConfig& config() const { return config_; }
  PlanResult plan(const Costmap& costmap, const sim::Pose2& start, const sim::Pose2& goal);

 private:
  struct GridPath {
    std::vector<int> cells;
    std::vector<double> g;  // cumulative cost at each cell
  };
  bool search(const Costmap& costmap, Cell start, Cell goal, GridPath& out, int& expanded);
  bool traversable(const Costmap& costmap, int ix, int iy) const;
  bool segmentCost(const Costmap& costmap, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                   double& cost) const;
  double stepFactor(std::uint8_t cost) const;
  /// Chooses a yaw per pose; returns the index of the first unfixable pose, or -1 on success.
  int assignYaw(const Costmap& costmap, Path2& path, const sim::Pose2& start,
                const sim::Pose2& goal) const;

  AStarConfig config_;
  // Search buffers, sized to the costmap.
  std::vector<float> g_;
  std::vector<int> parent_;
  std::vector<std::uint32_t> visit_stamp_;
  std::vector<std::uint32_t> closed_stamp_;
  std::uint32_t stamp_ = 0;
  std::vector<std::uint8_t> blocked_;  // spots where no yaw fits, for the current plan() call
  Cell start_cell_, goal_cell_;
  Eigen::Vector2d start_xy_, goal_xy_;
};

}  // namespace evb::planning
