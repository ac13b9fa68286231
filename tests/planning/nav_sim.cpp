// Test-only 2D workstation, rasteriser, analytic laser ray-caster and kinematic base.
#include "tests/planning/nav_sim.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace evb::planning::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double rayBox(const Box2& b, double ox, double oy, double dx, double dy) {
  double tmin = 0.0, tmax = kInf;
  const double o[2] = {ox, oy}, d[2] = {dx, dy};
  const double lo[2] = {b.cx - b.hx, b.cy - b.hy}, hi[2] = {b.cx + b.hx, b.cy + b.hy};
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return kInf;
      continue;
    }
    double t1 = (lo[a] - o[a]) / d[a], t2 = (hi[a] - o[a]) / d[a];
    if (t1 > t2) std::swap(t1, t2);
    tmin = std::max(tmin, t1);
    tmax = std::min(tmax, t2);
    if (tmin > tmax) return kInf;
  }
  return tmin;
}

double rayCircle(const Circle2& c, double ox, double oy, double dx, double dy) {
  const double fx = ox - c.cx, fy = oy - c.cy;
  const double b = fx * dx + fy * dy, cc = fx * fx + fy * fy - c.r * c.r;
  const double disc = b * b - cc;
  if (disc < 0.0) return kInf;
  const double s = std::sqrt(disc);
  const double t1 = -b - s, t2 = -b + s;
  if (t1 >= 0.0) return t1;
  if (t2 >= 0.0) return 0.0;  // inside
  return kInf;
}

void addWalls(Scene2& s, double x0, double y0, double x1, double y1) {
  const double t = 0.05;
  s.boxes.push_back({0.5 * (x0 + x1), y0 - t, 0.5 * (x1 - x0) + 2 * t, t});
  s.boxes.push_back({0.5 * (x0 + x1), y1 + t, 0.5 * (x1 - x0) + 2 * t, t});
  s.boxes.push_back({x0 - t, 0.5 * (y0 + y1), t, 0.5 * (y1 - y0) + 2 * t});
  s.boxes.push_back({x1 + t, 0.5 * (y0 + y1), t, 0.5 * (y1 - y0) + 2 * t});
}

}  // namespace

double Scene2::raycast(double ox, double oy, double dx, double dy) const {
  double best = kInf;
  for (const auto& b : boxes) best = std::min(best, rayBox(b, ox, oy, dx, dy));
  for (const auto& c : circles) best = std::min(best, rayCircle(c, ox, oy, dx, dy));
  return best;
}

bool Scene2::collides(const sim::Pose2& pose, const Footprint& f) const {
  // Separating axes for box vs rectangle; circle vs rectangle by closest point.
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double hl = 0.5 * f.length_m, hw = 0.5 * f.width_m;
  for (const auto& b : boxes) {
    const double dx = b.cx - pose.x, dy = b.cy - pose.y;
    // Axes of the box (world x, y).
    const double ex = hl * std::abs(c) + hw * std::abs(s), ey = hl * std::abs(s) + hw * std::abs(c);
    if (std::abs(dx) >= b.hx + ex || std::abs(dy) >= b.hy + ey) continue;
    // Axes of the robot.
    const double px = std::abs(c * dx + s * dy), py = std::abs(-s * dx + c * dy);
    const double bx = b.hx * std::abs(c) + b.hy * std::abs(s),
                 by = b.hx * std::abs(s) + b.hy * std::abs(c);
    if (px >= hl + bx || py >= hw + by) continue;
    return true;
  }
  for (const auto& ci : circles) {
    const double dx = ci.cx - pose.x, dy = ci.cy - pose.y;
    const double lx = std::clamp(c * dx + s * dy, -hl, hl),
                 ly = std::clamp(-s * dx + c * dy, -hw, hw);
    const double qx = c * dx + s * dy - lx, qy = -s * dx + c * dy - ly;
    if (qx * qx + qy * qy < ci.r * ci.r) return true;
  }
  return false;
}

Scene2 workstationScene() {
  // The footprints of assets/scenarios/case_a.json at laser height.
  Scene2 s;
  addWalls(s, -4.5, -3.5, 4.5, 3.5);
  s.boxes.push_back({0.0, 0.0, 1.1, 0.6});    // table 2.2 x 1.2
  s.boxes.push_back({-1.85, 0.0, 0.5, 0.5});  // KR500 left
  s.boxes.push_back({1.85, 0.0, 0.5, 0.5});   // KR500 right
  for (double x : {-1.6, 1.6}) {
    for (double y : {-1.9, 1.9}) s.boxes.push_back({x, y, 0.35, 0.25});  // bins 0.7 x 0.5
  }
  return s;
}

Scene2 corridorScene() {
  Scene2 s;
  addWalls(s, -5.0, -2.0, 5.0, 2.0);
  // Two blocks leave a 1.0 m corridor along x at y in [-0.5, 0.5], open at both ends into rooms
  // that are separated by the blocks.
  s.boxes.push_back({0.0, 1.25, 3.0, 0.75});
  s.boxes.push_back({0.0, -1.25, 3.0, 0.75});
  return s;
}

std::vector<sim::Pose2> WorkstationPoses::all() const {
  return {view_top,
          view_bottom,
          grasp_top_left,
          grasp_bottom_right,
          place_cover_plate_a,
          place_battery_module,
          place_cover_plate_b,
          place_l_bracket};
}

sim::OccupancyGrid rasterize(const Scene2& scene, double res, double x0, double y0, double x1,
                             double y1) {
  sim::OccupancyGrid g;
  g.resolution_m = res;
  g.width = static_cast<int>(std::lround((x1 - x0) / res));
  g.height = static_cast<int>(std::lround((y1 - y0) / res));
  g.origin = {x0, y0, 0.0};
  g.cells.assign(static_cast<std::size_t>(g.width) * g.height, 0);
  const double eps = 1e-9;
  for (int iy = 0; iy < g.height; ++iy) {
    const double cy0 = y0 + iy * res, cy1 = cy0 + res;
    for (int ix = 0; ix < g.width; ++ix) {
      const double cx0 = x0 + ix * res, cx1 = cx0 + res;
      bool occ = false;
      for (const auto& b : scene.boxes) {
        if (cx1 > b.cx - b.hx + eps && cx0 < b.cx + b.hx - eps && cy1 > b.cy - b.hy + eps &&
            cy0 < b.cy + b.hy - eps) {
          occ = true;
          break;
        }
      }
      for (const auto& c : scene.circles) {
        if (occ) break;
        const double qx = std::clamp(c.cx, cx0, cx1), qy = std::clamp(c.cy, cy0, cy1);
        occ = (qx - c.cx) * (qx - c.cx) + (qy - c.cy) * (qy - c.cy) < c.r * c.r;
      }
      g.cells[static_cast<std::size_t>(iy) * g.width + ix] = occ ? 100 : 0;
    }
  }
  return g;
}

sim::OccupancyGrid workstationGrid() {
  return rasterize(workstationScene(), 0.05, -4.85, -3.85, 4.85, 3.85);
}

sim::OccupancyGrid corridorGrid() {
  return rasterize(corridorScene(), 0.05, -5.25, -2.25, 5.25, 2.25);
}

std::vector<sim::LaserScan> LaserSim::scan(const Scene2& scene, const sim::Pose2& X_WB,
                                           double time_s, std::mt19937_64& rng) const {
  struct Mount {
    const char* frame;
    double x, y, yaw;
  };
  const Mount mounts[2] = {{"laser_front", 0.464, -0.256, -M_PI / 4},
                           {"laser_rear", -0.464, 0.256, 3 * M_PI / 4}};
  std::normal_distribution<double> noise(0.0, noise_sigma_m);
  std::vector<sim::LaserScan> out;
  const double c = std::cos(X_WB.yaw), s = std::sin(X_WB.yaw);
  for (const auto& m : mounts) {
    sim::LaserScan scan;
    scan.frame = m.frame;
    scan.time_s = time_s;
    scan.angle_min_rad = -0.5 * fov_rad;
    scan.angle_increment_rad = fov_rad / (beams - 1);
    scan.range_min_m = 0.1;
    scan.range_max_m = range_max_m;
    scan.X_BL =
        Eigen::Translation3d(m.x, m.y, 0.117) * Eigen::AngleAxisd(m.yaw, Eigen::Vector3d::UnitZ());
    const double ox = X_WB.x + c * m.x - s * m.y, oy = X_WB.y + s * m.x + c * m.y;
    scan.X_WL_true = Eigen::Translation3d(ox, oy, 0.117) *
                     Eigen::AngleAxisd(X_WB.yaw + m.yaw, Eigen::Vector3d::UnitZ());
    scan.ranges_m.resize(beams);
    for (int i = 0; i < beams; ++i) {
      const double a = X_WB.yaw + m.yaw + scan.angle_min_rad + i * scan.angle_increment_rad;
      const double r = scene.raycast(ox, oy, std::cos(a), std::sin(a));
      scan.ranges_m[i] = r > range_max_m ? std::numeric_limits<float>::infinity()
                                         : static_cast<float>(r + noise(rng));
    }
    out.push_back(std::move(scan));
  }
  return out;
}

KinematicBase::KinematicBase(const sim::Pose2& start, BaseLimits limits, std::uint64_t seed)
    : true_(start), odom_(start), limits_(limits), rng_(seed) {}

void KinematicBase::step(const BaseTwist& cmd, double dt) {
  // Ramp toward the (speed-clamped) command within the acceleration limits.
  BaseTwist target = cmd;
  const double v = std::hypot(target.vx, target.vy);
  if (v > limits_.max_linear_speed_mps) {
    target.vx *= limits_.max_linear_speed_mps / v;
    target.vy *= limits_.max_linear_speed_mps / v;
  }
  target.wz =
      std::clamp(target.wz, -limits_.max_angular_speed_radps, limits_.max_angular_speed_radps);
  const double dvx = target.vx - vel_.vx, dvy = target.vy - vel_.vy;
  const double dv = std::hypot(dvx, dvy), max_dv = limits_.max_linear_accel_mps2 * dt;
  const double k = dv > max_dv ? max_dv / dv : 1.0;
  vel_.vx += k * dvx;
  vel_.vy += k * dvy;
  const double max_dw = limits_.max_angular_accel_radps2 * dt;
  vel_.wz += std::clamp(target.wz - vel_.wz, -max_dw, max_dw);
  // Body-frame displacement over the step, applied to the truth and (with drift) to the odometry.
  const double dx = vel_.vx * dt, dy = vel_.vy * dt, dth = vel_.wz * dt;
  auto apply = [](sim::Pose2& p, double bx, double by, double bth) {
    const double mid = p.yaw + 0.5 * bth;
    p.x += std::cos(mid) * bx - std::sin(mid) * by;
    p.y += std::sin(mid) * bx + std::cos(mid) * by;
    p.yaw = wrapAngle(p.yaw + bth);
  };
  apply(true_, dx, dy, dth);
  const double d = std::hypot(dx, dy);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sl = linear_per_m * std::sqrt(d);
  const double sa = angular_per_rad * std::sqrt(std::abs(dth)) + angular_per_m * std::sqrt(d);
  apply(odom_, dx + sl * n01(rng_), dy + sl * n01(rng_), dth + sa * n01(rng_));
}

DriveResult drive(Navigator& nav, Scene2& scene, const sim::Pose2& start, const sim::Pose2& goal,
                  const DriveOptions& o) {
  DriveResult r;
  KinematicBase own_base(start, nav.config().robot.limits, o.seed);
  KinematicBase& base = o.base ? *o.base : own_base;
  LaserSim lasers;
  std::mt19937_64 rng(o.seed * 7919 + 13);
  const sim::Pose2 init{start.x + o.amcl_init_error.x, start.y + o.amcl_init_error.y,
                        wrapAngle(start.yaw + o.amcl_init_error.yaw)};
  if (!nav.amcl().initialized()) nav.initializePose(init, o.amcl_sigma_xy_m, o.amcl_sigma_yaw_rad);
  nav.start(goal);
  std::vector<sim::LaserScan> scans;
  double t = o.start_time_s;
  for (int tick = 0; t < o.start_time_s + o.max_time_s;
       ++tick, t = o.start_time_s + tick * o.dt_s) {
    if (o.on_tick) o.on_tick(t, base.truePose(), scene);
    if (tick % o.scan_every == 0) scans = lasers.scan(scene, base.truePose(), t, rng);
    NavUpdate u = nav.update(base.odometry(), scans, t);
    if (tick == 1) r.initial_path_m = pathLength(nav.globalPath());
    if (tick % o.scan_every == 0) {
      const sim::Pose2 e = nav.estimate(), g = base.truePose();
      const double err = std::hypot(e.x - g.x, e.y - g.y);
      r.loc_errors_m.push_back(err);
      r.max_loc_error_m = std::max(r.max_loc_error_m, err);
    }
    if (u.status == NavStatus::kSucceeded || u.status == NavStatus::kFailed) {
      r.status = u.status;
      r.reason = u.reason;
      break;
    }
    base.step(u.cmd_vel, o.dt_s);
    r.max_speed_mps = std::max(r.max_speed_mps, std::hypot(base.velocity().vx, base.velocity().vy));
    r.max_wz_radps = std::max(r.max_wz_radps, std::abs(base.velocity().wz));
    if (!r.collided && scene.collides(base.truePose(), nav.config().robot.footprint)) {
      r.collided = true;
      r.first_collision_s = t;
      r.first_collision_pose = base.truePose();
    }
    r.status = u.status;
  }
  r.time_s = t - o.start_time_s;
  r.end_time_s = t;
  r.true_pose = base.truePose();
  r.estimate = nav.estimate();
  return r;
}

}  // namespace evb::planning::testing
