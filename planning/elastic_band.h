// Local planner: the elastic band of Quinlan and Khatib over the costmap. Bubbles
// B(b) = {q : ||b - q|| < p(b)} (the paper's eq. 2) of free space around each configuration b,
// deformed by internal contraction and external repulsion forces.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "planning/costmap.h"
#include "planning/nav_types.h"

namespace evb::planning {

/// One bubble: centre b with the yaw the base has there, and p(b), the radius of the free disc for
/// the base's centre (clearance to the nearest lethal cell minus the inscribed radius).
struct Bubble {
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  double yaw = 0.0;
  double radius_m = 0.0;
};

struct ElasticBandConfig {
  double horizon_m = 4.0;    // bubbles this far ahead (arc length) are deformed and checked
  double influence_m = 0.5;  // repulsion acts on bubbles with p(b) below this
  double contraction_gain = 0.4;
  double repulsion_gain = 1.0;
  double step_m = 0.05;  // displacement per unit force and iteration
  int iterations = 4;
  int max_iterations = 20;       // more while a bubble's footprint still collides (new obstacle)
  double overlap = 0.9;          // neighbours are connected if |b_i - b_j| < overlap (p_i + p_j)
  double min_spacing_m = 0.05;   // closer neighbours always count as connected
  double max_spacing_m = 0.30;   // keeps footprint checks dense
  double max_radius_m = 1.0;     // p(b) is capped (far from obstacles nothing changes)
  double max_deviation_m = 0.8;  // robot farther than this from the band: broken
  double yaw_search_rad = 1.0;   // a bubble whose footprint collides may turn up to this much
};

/// The band from the robot to the goal. Guarantees after update() returned true: consecutive
/// bubbles within the horizon are connected and every bubble there has p(b) > 0 and a
/// collision-free rectangle footprint at its yaw; the first bubble is the robot, the last the goal.
class ElasticBand {
 public:
  explicit ElasticBand(ElasticBandConfig config = {});

  /// Replaces the band with bubbles along a global path (dense poses from AStar).
  void setPath(const Path2& path, const Costmap& costmap);
  /// Connects the robot, deforms the band against the costmap and checks it. Returns false when
  /// the band broke (no collision-free connected band): the caller should replan globally.
  bool update(const Costmap& costmap, const sim::Pose2& robot);

  bool empty() const { return bubbles_.empty(); }
  bool broken() const { return broken_; }
  const std::string& brokenReason() const { return broken_reason_; }
  const std::vector<Bubble>& bubbles() const { return bubbles_; }
  /// The band as poses (bubble centres with yaw).
  Path2 path() const;
  /// Arc length from the first bubble to the goal.
  double length() const;
  void clear();

 private:
  double radiusAt(const Costmap& costmap, const Eigen::Vector2d& p) const;
  bool connected(const Bubble& a, const Bubble& b) const;
  int horizonEnd() const;  // one past the last bubble within the horizon
  bool fail(const std::string& reason);

  ElasticBandConfig config_;
  std::vector<Bubble> bubbles_;
  double r_inscribed_ = 0.315;
  bool broken_ = false;
  std::string broken_reason_;
};

}  // namespace evb::planning
