// Test-only 2D simulation for the navigation suites and the benchmark: the workstation of the
// shipped scenarios (table in the middle, KR500s at its short ends, a bin at each corner) as boxes
// and cylinders, its rasterised occupancy grid, an analytic laser ray-caster and a kinematic
// holonomic base with acceleration limits and drifting odometry. Not the real World.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "planning/nav_types.h"
#include "planning/navigator.h"
#include "sim/types.h"

namespace evb::planning::testing {

/// An axis-aligned box footprint (centre, half extents) or a cylinder (centre, radius).
struct Box2 {
  double cx, cy, hx, hy;
};
struct Circle2 {
  double cx, cy, r;
};

/// What the lasers and the map see, in W.
struct Scene2 {
  std::vector<Box2> boxes;
  std::vector<Circle2> circles;
  /// Distance along the unit ray from `o` to the first surface, or +inf.
  double raycast(double ox, double oy, double dx, double dy) const;
  /// True if the base rectangle at `pose` overlaps any shape.
  bool collides(const sim::Pose2& pose, const Footprint& footprint) const;
};

/// The workstation of assets/scenarios/case_a.json as footprints: walls enclosing 9 x 7 m, table
/// 2.2 x 1.2 m at the origin, KR500 blocks 1 x 1 m at x = +-1.85, bins 0.7 x 0.5 m at (+-1.6,
/// +-1.9).
Scene2 workstationScene();
/// A straight corridor 1.0 m wide and 6 m long between two closed rooms (for blockage tests).
Scene2 corridorScene();

/// Named base poses of case A (-y side toward the table or bin, 0.10 m clearance).
struct WorkstationPoses {
  sim::Pose2 start{-3.6, -2.9, 0.0};
  sim::Pose2 view_top{-0.363, 1.015, 0.0};
  sim::Pose2 view_bottom{0.363, -1.015, M_PI};
  sim::Pose2 grasp_top_left{-1.363, 1.015, 0.0};
  sim::Pose2 grasp_bottom_right{1.137, -1.015, M_PI};
  sim::Pose2 place_cover_plate_a{-0.835, -1.537, -M_PI / 2};
  sim::Pose2 place_battery_module{0.835, -2.263, M_PI / 2};
  sim::Pose2 place_cover_plate_b{-0.835, 2.263, -M_PI / 2};
  sim::Pose2 place_l_bracket{0.835, 1.537, M_PI / 2};
  std::vector<sim::Pose2> all() const;
};

/// Rasterises the scene: a cell is occupied (100) if its square overlaps a shape, else free (0).
sim::OccupancyGrid rasterize(const Scene2& scene, double resolution_m, double x0, double y0,
                             double x1, double y1);

/// The workstation (or corridor) rasterised at 0.05 m over the room plus its walls.
sim::OccupancyGrid workstationGrid();
sim::OccupancyGrid corridorGrid();

/// The two S300 lasers of kmr_iiwa.json/URDF: 541 beams over 270 deg, noise sigma 0.01 m.
struct LaserSim {
  std::vector<sim::LaserScan> scan(const Scene2& scene, const sim::Pose2& X_WB_true, double time_s,
                                   std::mt19937_64& rng) const;
  int beams = 541;
  double fov_rad = 270.0 * M_PI / 180.0;
  double noise_sigma_m = 0.01;
  double range_max_m = 29.0;
};

/// Kinematic holonomic base: body-frame velocity commands ramped within the acceleration limits,
/// true pose integrated exactly, odometry with random-walk drift (kmr_iiwa.json odometry_noise).
class KinematicBase {
 public:
  KinematicBase(const sim::Pose2& start, BaseLimits limits, std::uint64_t seed);
  void step(const BaseTwist& cmd, double dt_s);
  const sim::Pose2& truePose() const { return true_; }
  const sim::Pose2& odometry() const { return odom_; }
  const BaseTwist& velocity() const { return vel_; }

  double linear_per_m = 0.01, angular_per_rad = 0.01, angular_per_m = 0.002;

 private:
  sim::Pose2 true_, odom_;
  BaseTwist vel_;
  BaseLimits limits_;
  std::mt19937_64 rng_;
};

/// One closed-loop drive: Navigator + kinematic base + lasers at 12.5 Hz, control at 25 Hz.
struct DriveOptions {
  double dt_s = 0.04;
  int scan_every = 2;  // ticks between scans
  double max_time_s = 120.0;
  std::uint64_t seed = 1;
  sim::Pose2 amcl_init_error;  // added to the true start pose for AMCL's initial mean
  double amcl_sigma_xy_m = 0.05;
  double amcl_sigma_yaw_rad = 0.03;
  // Called every tick with the time, the true pose and the scene (tests spawn obstacles here).
  std::function<void(double, const sim::Pose2&, Scene2&)> on_tick;
  // For chained drives: continue with this base (its pose and odometry) and from this time.
  KinematicBase* base = nullptr;
  double start_time_s = 0.0;
};
struct DriveResult {
  NavStatus status = NavStatus::kIdle;
  std::string reason;
  double time_s = 0.0;
  sim::Pose2 true_pose;
  sim::Pose2 estimate;
  bool collided = false;  // true footprint ever overlapped the scene
  double first_collision_s = -1.0;
  sim::Pose2 first_collision_pose;
  double max_loc_error_m = 0.0;      // |estimate - truth| over the drive
  std::vector<double> loc_errors_m;  // per scan
  double max_speed_mps = 0.0, max_wz_radps = 0.0;
  double initial_path_m = 0.0;
  double end_time_s = 0.0;
};
/// Drives `nav` (already constructed over the scene's map) from `start` to `goal` until it
/// finishes or max_time_s passes.
DriveResult drive(Navigator& nav, Scene2& scene, const sim::Pose2& start, const sim::Pose2& goal,
                  const DriveOptions& options);

}  // namespace evb::planning::testing
