// Elastic band: bubble creation, contraction/repulsion deformation, insertion/removal, checks.
#include "planning/elastic_band.h"

#include <algorithm>
#include <cmath>

namespace evb::planning {

ElasticBand::ElasticBand(ElasticBandConfig config) : config_(config) {}

void ElasticBand::clear() {
  bubbles_.clear();
  broken_ = false;
  broken_reason_.clear();
}

bool ElasticBand::fail(const std::string& reason) {
  broken_ = true;
  broken_reason_ = reason;
  return false;
}

double ElasticBand::radiusAt(const Costmap& costmap, const Eigen::Vector2d& p) const {
  return std::min(costmap.distanceAt(p.x(), p.y()) - r_inscribed_, config_.max_radius_m);
}

bool ElasticBand::connected(const Bubble& a, const Bubble& b) const {
  const double d = (a.b - b.b).norm();
  if (d > config_.max_spacing_m) return false;
  return d <= config_.min_spacing_m || d < config_.overlap * (a.radius_m + b.radius_m);
}

int ElasticBand::horizonEnd() const {
  double s = 0.0;
  const int n = static_cast<int>(bubbles_.size());
  for (int i = 1; i < n; ++i) {
    s += (bubbles_[i].b - bubbles_[i - 1].b).norm();
    if (s > config_.horizon_m) return i + 1;
  }
  return n;
}

void ElasticBand::setPath(const Path2& path, const Costmap& costmap) {
  clear();
  r_inscribed_ = costmap.config().footprint.inscribedRadius();
  if (path.empty()) return;
  // Keep a pose every ~max_spacing along the dense path, always the last one; insertion in update()
  // fills any gap the bubble radii require.
  double since = 0.0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) since += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
    if (i == 0 || i + 1 == path.size() || since >= 0.5 * config_.max_spacing_m) {
      Bubble bub;
      bub.b = {path[i].x, path[i].y};
      bub.yaw = path[i].yaw;
      bub.radius_m = radiusAt(costmap, bub.b);
      bubbles_.push_back(bub);
      since = 0.0;
    }
  }
}

bool ElasticBand::update(const Costmap& costmap, const sim::Pose2& robot) {
  if (bubbles_.empty()) return fail("empty band");
  r_inscribed_ = costmap.config().footprint.inscribedRadius();
  broken_ = false;
  broken_reason_.clear();
  const Eigen::Vector2d p_robot(robot.x, robot.y);

  // 1. Connect the robot: drop the bubbles it has passed (nearest segment among the first ones).
  {
    const int n = static_cast<int>(bubbles_.size());
    const int search = std::min(n, 40);
    int best_seg = -1;
    double best_d = 1e30, best_t = 0.0;
    for (int i = 0; i + 1 < search; ++i) {
      const Eigen::Vector2d a = bubbles_[i].b, ab = bubbles_[i + 1].b - a;
      const double len2 = ab.squaredNorm();
      const double t = len2 > 1e-12 ? std::clamp((p_robot - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const double d = (a + t * ab - p_robot).norm();
      if (d < best_d) {
        best_d = d;
        best_seg = i;
        best_t = t;
      }
    }
    if (best_seg < 0) {  // single bubble: the goal
      best_d = (bubbles_[0].b - p_robot).norm();
      best_seg = 0;
      best_t = 0.0;
    }
    if (best_d > config_.max_deviation_m) return fail("robot left the band");
    // Keep bubble best_seg + 1 (ahead of the robot); if the robot has almost reached it, drop it.
    int first_kept = std::min(best_seg + 1, n - 1);
    if (best_t <= 0.0 && best_seg == 0) first_kept = 0;
    if (first_kept < n - 1 && (bubbles_[first_kept].b - p_robot).norm() < config_.min_spacing_m) {
      ++first_kept;
    }
    bubbles_.erase(bubbles_.begin(), bubbles_.begin() + first_kept);
    Bubble rb;
    rb.b = p_robot;
    rb.yaw = robot.yaw;
    rb.radius_m = radiusAt(costmap, p_robot);
    bubbles_.insert(bubbles_.begin(), rb);
  }

  // 2. Deform the bubbles within the horizon (the first = robot and the last = goal stay fixed).
  auto anyCollision = [&] {
    const int end = std::min<int>(horizonEnd(), static_cast<int>(bubbles_.size()) - 1);
    for (int i = 1; i < end; ++i) {
      if (costmap.footprintCollides({bubbles_[i].b.x(), bubbles_[i].b.y(), bubbles_[i].yaw})) {
        return true;
      }
    }
    return false;
  };
  for (int it = 0; it < config_.max_iterations; ++it) {
    if (it >= config_.iterations && !anyCollision()) break;
    const int end = std::min<int>(horizonEnd(), static_cast<int>(bubbles_.size()) - 1);
    for (int i = 1; i < end; ++i) {
      Bubble& bub = bubbles_[i];
      const Eigen::Vector2d to_prev = bubbles_[i - 1].b - bub.b,
                            to_next = bubbles_[i + 1].b - bub.b;
      if (to_prev.norm() < 1e-9 || to_next.norm() < 1e-9) continue;
      Eigen::Vector2d force =
          config_.contraction_gain * (to_prev.normalized() + to_next.normalized());
      bub.radius_m = radiusAt(costmap, bub.b);
      if (bub.radius_m < config_.influence_m) {
        const Eigen::Vector2d grad = costmap.distanceGradient(bub.b.x(), bub.b.y());
        force += config_.repulsion_gain * (config_.influence_m - bub.radius_m) /
                 config_.influence_m * grad;
      }
      // Only the normal component deforms the band; the tangential one would just slide bubbles.
      const Eigen::Vector2d tangent = (bubbles_[i + 1].b - bubbles_[i - 1].b).normalized();
      force -= force.dot(tangent) * tangent;
      Eigen::Vector2d delta = config_.step_m * force;
      // A bubble may move at most half its own radius, so it stays within its free disc.
      const double max_move = std::max(0.5 * bub.radius_m, 0.5 * costmap.resolution());
      if (delta.norm() > max_move) delta *= max_move / delta.norm();
      const Eigen::Vector2d moved = bub.b + delta;
      const double r_new = radiusAt(costmap, moved);
      if (r_new > 0.0 || r_new > bub.radius_m) {
        bub.b = moved;
        bub.radius_m = r_new;
      }
    }
  }

  // 3. Insert bubbles where neighbours do not overlap, remove redundant ones (within the horizon).
  {
    int end = std::min<int>(horizonEnd(), static_cast<int>(bubbles_.size()));
    for (int i = 0; i + 1 < end && bubbles_.size() < 2000;) {
      Bubble& a = bubbles_[i];
      const Bubble& c = bubbles_[i + 1];
      a.radius_m = radiusAt(costmap, a.b);
      if (connected(a, c)) {
        ++i;
        continue;
      }
      if ((a.b - c.b).norm() < 0.5 * costmap.resolution()) return fail("band collapsed");
      Bubble mid;
      mid.b = 0.5 * (a.b + c.b);
      mid.yaw = a.yaw + 0.5 * wrapAngle(c.yaw - a.yaw);
      mid.radius_m = radiusAt(costmap, mid.b);
      if (mid.radius_m <= 0.0) {
        // Try to push the new bubble off the obstacle along the distance gradient.
        for (int k = 0; k < 6 && mid.radius_m <= 0.0; ++k) {
          const Eigen::Vector2d g = costmap.distanceGradient(mid.b.x(), mid.b.y());
          if (g.norm() < 1e-6) break;
          mid.b += costmap.resolution() * g.normalized();
          mid.radius_m = radiusAt(costmap, mid.b);
        }
        if (mid.radius_m <= 0.0) return fail("band blocked by an obstacle");
      }
      bubbles_.insert(bubbles_.begin() + i + 1, mid);
      ++end;
    }
    for (int i = 1; i + 1 < std::min<int>(horizonEnd(), static_cast<int>(bubbles_.size()));) {
      const Bubble& prev = bubbles_[i - 1];
      const Bubble& next = bubbles_[i + 1];
      if ((prev.b - next.b).norm() < 0.5 * config_.max_spacing_m && connected(prev, next)) {
        bubbles_.erase(bubbles_.begin() + i);
      } else {
        ++i;
      }
    }
  }

  // 4. Check: every bubble within the horizon has a collision-free footprint at some yaw near its
  // own (turn it if needed) and positive radius (the goal and the robot are exempt from p > 0).
  const int end = horizonEnd();
  for (int i = 1; i < end; ++i) {
    Bubble& bub = bubbles_[i];
    const bool is_goal = i + 1 == static_cast<int>(bubbles_.size());
    if (!is_goal && bub.radius_m <= 0.0) return fail("bubble without free space");
    if (!costmap.footprintCollides({bub.b.x(), bub.b.y(), bub.yaw})) continue;
    if (is_goal) return fail("goal footprint in collision");
    bool fixed = false;
    for (double d = 0.05; d <= config_.yaw_search_rad && !fixed; d += 0.05) {
      for (double sgn : {1.0, -1.0}) {
        const double yaw = wrapAngle(bub.yaw + sgn * d);
        if (!costmap.footprintCollides({bub.b.x(), bub.b.y(), yaw})) {
          bub.yaw = yaw;
          fixed = true;
          break;
        }
      }
    }
    if (!fixed) return fail("footprint collides along the band");
  }
  return true;
}

Path2 ElasticBand::path() const {
  Path2 out;
  out.reserve(bubbles_.size());
  for (const auto& b : bubbles_) out.push_back({b.b.x(), b.b.y(), b.yaw});
  return out;
}

double ElasticBand::length() const {
  double s = 0.0;
  for (std::size_t i = 1; i < bubbles_.size(); ++i) s += (bubbles_[i].b - bubbles_[i - 1].b).norm();
  return s;
}

}  // namespace evb::planning
