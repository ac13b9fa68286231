// Costmap layers: static, laser obstacles (marking/clearing by ray tracing) and inflation.
#include "planning/costmap.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace evb::planning {

Costmap::Costmap(std::shared_ptr<const OccupancyMap> static_map, CostmapConfig config)
    : static_map_(std::move(static_map)), config_(config) {
  const std::size_t n = static_cast<std::size_t>(width()) * height();
  obstacle_.assign(n, 0);
  cost_.assign(n, kFree);
  distance_m_.assign(n, 0.0f);
  // Sample points of the rectangle, at most one cell apart, including its boundary.
  const double h = resolution();
  const double hl = 0.5 * config_.footprint.length_m, hw = 0.5 * config_.footprint.width_m;
  const int nx = std::max(1, static_cast<int>(std::ceil(2 * hl / h)));
  const int ny = std::max(1, static_cast<int>(std::ceil(2 * hw / h)));
  for (int i = 0; i <= nx; ++i) {
    for (int j = 0; j <= ny; ++j) {
      footprint_samples_.emplace_back(-hl + 2 * hl * i / nx, -hw + 2 * hw * j / ny);
    }
  }
  refresh();
}

std::uint8_t Costmap::cost(int ix, int iy) const {
  if (!inBounds(ix, iy)) return kLethal;
  return cost_[index(ix, iy)];
}

std::uint8_t Costmap::costAt(double x, double y) const {
  Cell c = worldToCell(x, y);
  return cost(c.ix, c.iy);
}

bool Costmap::obstacleMarked(int ix, int iy) const {
  return inBounds(ix, iy) && obstacle_[index(ix, iy)] != 0;
}

float Costmap::distance(int ix, int iy) const {
  if (!inBounds(ix, iy)) return 0.0f;
  return distance_m_[index(ix, iy)];
}

double Costmap::distanceAt(double x, double y) const {
  const double cx = (x - static_map_->originX()) / resolution() - 0.5;
  const double cy = (y - static_map_->originY()) / resolution() - 0.5;
  if (cx < -0.5 || cy < -0.5 || cx > width() - 0.5 || cy > height() - 0.5) return 0.0;
  return bilinear(distance_m_, width(), height(), cx, cy);
}

Eigen::Vector2d Costmap::distanceGradient(double x, double y) const {
  const double e = resolution();
  return {(distanceAt(x + e, y) - distanceAt(x - e, y)) / (2 * e),
          (distanceAt(x, y + e) - distanceAt(x, y - e)) / (2 * e)};
}

double Costmap::footprintClearance(const sim::Pose2& pose) const {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  double clearance = std::numeric_limits<double>::infinity();
  const double ox = static_map_->originX(), oy = static_map_->originY(), inv = 1.0 / resolution();
  for (const auto& p : footprint_samples_) {
    const double x = pose.x + c * p.x() - s * p.y();
    const double y = pose.y + s * p.x() + c * p.y();
    // Nearest cell centre's distance: cheap and within half a cell of the bilinear value.
    const int ix = static_cast<int>(std::floor((x - ox) * inv));
    const int iy = static_cast<int>(std::floor((y - oy) * inv));
    clearance = std::min(clearance, static_cast<double>(distance(ix, iy)));
  }
  return clearance;
}

template <class Visit>
bool Costmap::anyCellUnderFootprint(const sim::Pose2& pose, double padding_m, Visit&& visit) const {
  // The rows the rectangle covers, each between the two edges it crosses.
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double hl = 0.5 * config_.footprint.length_m + padding_m,
               hw = 0.5 * config_.footprint.width_m + padding_m;
  Eigen::Vector2d corners[4];
  const double sx[4] = {hl, -hl, -hl, hl}, sy[4] = {hw, hw, -hw, -hw};
  double ymin = 1e30, ymax = -1e30;
  for (int k = 0; k < 4; ++k) {
    corners[k] = {pose.x + c * sx[k] - s * sy[k], pose.y + s * sx[k] + c * sy[k]};
    ymin = std::min(ymin, corners[k].y());
    ymax = std::max(ymax, corners[k].y());
  }
  const double ox = static_map_->originX(), oy = static_map_->originY(), h = resolution();
  const int iy0 = static_cast<int>(std::ceil((ymin - oy) / h - 0.5));
  const int iy1 = static_cast<int>(std::floor((ymax - oy) / h - 0.5));
  for (int iy = iy0; iy <= iy1; ++iy) {
    const double yc = oy + (iy + 0.5) * h;
    double xl = 1e30, xr = -1e30;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d& a = corners[k];
      const Eigen::Vector2d& b = corners[(k + 1) % 4];
      if ((a.y() - yc) * (b.y() - yc) > 0.0) continue;
      double x;
      if (std::abs(b.y() - a.y()) < 1e-12) {
        xl = std::min({xl, a.x(), b.x()});
        xr = std::max({xr, a.x(), b.x()});
        continue;
      }
      x = a.x() + (yc - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      xl = std::min(xl, x);
      xr = std::max(xr, x);
    }
    if (xl > xr) continue;
    const int ix0 = static_cast<int>(std::ceil((xl - ox) / h - 0.5));
    const int ix1 = static_cast<int>(std::floor((xr - ox) / h - 0.5));
    for (int ix = ix0; ix <= ix1; ++ix) {
      if (visit(ix, iy)) return true;
    }
  }
  return false;
}

bool Costmap::footprintCollides(const sim::Pose2& pose, double padding_m) const {
  const double slack = 0.75 * resolution();  // the pose is within 0.71 cell of its cell's centre
  const double centre = distanceAt(pose.x, pose.y);
  if (centre >
      config_.footprint.circumscribedRadius() + config_.footprint_padding_m * 1.5 + slack) {
    return false;
  }
  if (centre < config_.footprint.inscribedRadius() - slack) return true;
  // Exact test: is any lethal cell centre inside the rectangle?
  return anyCellUnderFootprint(pose, padding_m,
                               [&](int ix, int iy) { return cost(ix, iy) == kLethal; });
}

void Costmap::markObstacle(double x, double y) {
  Cell c = worldToCell(x, y);
  if (inBounds(c.ix, c.iy)) obstacle_[index(c.ix, c.iy)] = 1;
}

void Costmap::clearObstaclesFartherThan(double x, double y, double radius_m) {
  const double r2 = radius_m * radius_m;
  for (int iy = 0; iy < height(); ++iy) {
    for (int ix = 0; ix < width(); ++ix) {
      const Eigen::Vector2d c = cellCenter(ix, iy);
      if ((c.x() - x) * (c.x() - x) + (c.y() - y) * (c.y() - y) > r2) obstacle_[index(ix, iy)] = 0;
    }
  }
  refresh();
}

void Costmap::clearObstaclesNear(double x, double y, double radius_m) {
  const double r2 = radius_m * radius_m;
  for (int iy = 0; iy < height(); ++iy) {
    for (int ix = 0; ix < width(); ++ix) {
      const Eigen::Vector2d c = cellCenter(ix, iy);
      if ((c.x() - x) * (c.x() - x) + (c.y() - y) * (c.y() - y) <= r2) obstacle_[index(ix, iy)] = 0;
    }
  }
  refresh();
}

void Costmap::clearObstacleLayer() {
  std::fill(obstacle_.begin(), obstacle_.end(), 0);
  refresh();
}

void Costmap::traceBeam(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool mark_end) {
  // Amanatides-Woo grid traversal: clears every cell the beam crosses before its end cell.
  const double inv = 1.0 / resolution();
  double fx = (from.x() - static_map_->originX()) * inv,
         fy = (from.y() - static_map_->originY()) * inv;
  double tx = (to.x() - static_map_->originX()) * inv, ty = (to.y() - static_map_->originY()) * inv;
  int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
  const int ex = static_cast<int>(std::floor(tx)), ey = static_cast<int>(std::floor(ty));
  const double dx = tx - fx, dy = ty - fy;
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  const double tdx = dx != 0 ? std::abs(1.0 / dx) : 1e30, tdy = dy != 0 ? std::abs(1.0 / dy) : 1e30;
  double tmx = dx != 0 ? ((dx > 0 ? (ix + 1 - fx) : (fx - ix)) * tdx) : 1e30;
  double tmy = dy != 0 ? ((dy > 0 ? (iy + 1 - fy) : (fy - iy)) * tdy) : 1e30;
  const int max_steps = std::abs(ex - ix) + std::abs(ey - iy) + 2;
  for (int step = 0; step < max_steps; ++step) {
    if (ix == ex && iy == ey) break;
    if (inBounds(ix, iy)) obstacle_[index(ix, iy)] = 0;
    if (tmx < tmy) {
      tmx += tdx;
      ix += sx;
    } else {
      tmy += tdy;
      iy += sy;
    }
  }
  if (mark_end && inBounds(ex, ey) && static_map_->distance(ex, ey) >= config_.static_ignore_m) {
    obstacle_[index(ex, ey)] = 1;
  }
}

void Costmap::updateFromScans(const sim::Pose2& X_WB, std::span<const sim::LaserScan> scans) {
  const double cb = std::cos(X_WB.yaw), sb = std::sin(X_WB.yaw);
  // Clear everything first, then mark, so one beam cannot clear another beam's fresh hit.
  std::vector<Eigen::Vector2d> hits;
  for (const auto& scan : scans) {
    const Eigen::Vector3d p_BL = scan.X_BL.translation();
    const Eigen::Matrix3d R_BL = scan.X_BL.linear();
    const double yaw_BL = std::atan2(R_BL(1, 0), R_BL(0, 0));
    const Eigen::Vector2d p_WL(X_WB.x + cb * p_BL.x() - sb * p_BL.y(),
                               X_WB.y + sb * p_BL.x() + cb * p_BL.y());
    const double yaw_WL = X_WB.yaw + yaw_BL;
    for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
      const double r = scan.ranges_m[i];
      const bool valid = std::isfinite(r) && r >= scan.range_min_m && r <= scan.range_max_m;
      // +inf or beyond range: no return, the beam cleared free space; -inf (too close) or NaN:
      // nothing is known along it (REP 117).
      const bool no_return = !valid && (r > scan.range_max_m);
      if (!valid && !no_return) continue;
      const double a =
          yaw_WL + scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
      const Eigen::Vector2d dir(std::cos(a), std::sin(a));
      const double reach = valid ? std::min(r, config_.raytrace_range_m) : config_.raytrace_range_m;
      traceBeam(p_WL, p_WL + reach * dir, false);
      if (valid && r <= config_.obstacle_range_m) hits.push_back(p_WL + r * dir);
    }
  }
  for (const auto& h : hits) {
    Cell c = worldToCell(h.x(), h.y());
    if (inBounds(c.ix, c.iy) && static_map_->distance(c.ix, c.iy) >= config_.static_ignore_m) {
      obstacle_[index(c.ix, c.iy)] = 1;
    }
  }
  // Nothing stands where the base itself stands: a mark under its body (an obstacle that has
  // gone since, which the lasers at its corners cannot see past the body to clear) is stale, and
  // would leave every plan from here starting in collision.
  anyCellUnderFootprint(X_WB, 0.0, [&](int ix, int iy) {
    if (inBounds(ix, iy)) obstacle_[index(ix, iy)] = 0;
    return false;
  });
  // Most scans clear and mark exactly what the last ones did (the static map's walls are not
  // marked): the distances and costs are then those of the last refresh.
  if (obstacle_ != refreshed_obstacle_) refresh();
}

void Costmap::refresh() {
  const std::size_t n = obstacle_.size();
  std::vector<std::uint8_t> lethal(n);
  for (int iy = 0; iy < height(); ++iy) {
    for (int ix = 0; ix < width(); ++ix) {
      const std::size_t i = index(ix, iy);
      lethal[i] = (obstacle_[i] || static_map_->occupied(ix, iy)) ? 1 : 0;
    }
  }
  distance_m_ = distanceTransformCells(lethal, width(), height());
  refreshed_obstacle_ = obstacle_;
  const float res = static_cast<float>(resolution());
  const double r_in = config_.footprint.inscribedRadius();
  for (std::size_t i = 0; i < n; ++i) {
    const double d = (distance_m_[i] *= res);
    if (lethal[i]) {
      cost_[i] = kLethal;
    } else if (d < r_in) {
      cost_[i] = kInscribed;
    } else if (d >= config_.inflation_radius_m) {
      cost_[i] = kFree;
    } else {
      cost_[i] = static_cast<std::uint8_t>(
          std::lround(kMaxInflated * std::exp(-config_.cost_scaling_per_m * (d - r_in))));
    }
  }
  ++version_;
}

}  // namespace evb::planning
