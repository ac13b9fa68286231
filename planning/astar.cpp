// A* over the costmap, shortcut smoothing, resampling and the footprint-aware yaw profile.
#include "planning/astar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace evb::planning {
namespace {

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
constexpr double kSqrt2 = 1.4142135623730951;

double octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  return (dx + dy) + (kSqrt2 - 2.0) * std::min(dx, dy);
}

}  // namespace

AStar::AStar(AStarConfig config) : config_(config) {}

double AStar::stepFactor(std::uint8_t cost) const {
  const double c = std::min<double>(cost, Costmap::kMaxInflated);
  return 1.0 + config_.cost_weight * c / Costmap::kMaxInflated;
}

bool AStar::traversable(const Costmap& costmap, int ix, int iy) const {
  if (!costmap.inBounds(ix, iy)) return false;
  const std::size_t i = static_cast<std::size_t>(iy) * costmap.width() + ix;
  if (!blocked_.empty() && blocked_[i]) return false;
  const std::uint8_t c = costmap.cost(ix, iy);
  if (c < Costmap::kInscribed) return true;
  if (c == Costmap::kLethal) return false;
  // The inscribed zone is allowed near the start and the goal: the base may legitimately stand
  // close to the table there (the footprint check on the real rectangle decides).
  const Eigen::Vector2d p = costmap.cellCenter(ix, iy);
  return (p - start_xy_).norm() <= config_.escape_radius_m ||
         (p - goal_xy_).norm() <= config_.escape_radius_m;
}

bool AStar::search(const Costmap& costmap, Cell start, Cell goal, GridPath& out, int& expanded) {
  const int w = costmap.width();
  const std::size_t n = static_cast<std::size_t>(w) * costmap.height();
  if (g_.size() != n) {
    g_.assign(n, 0.0f);
    parent_.assign(n, -1);
    visit_stamp_.assign(n, 0);
    closed_stamp_.assign(n, 0);
    stamp_ = 0;
  }
  if (++stamp_ == 0) {  // wrapped: reset the stamps
    std::fill(visit_stamp_.begin(), visit_stamp_.end(), 0);
    std::fill(closed_stamp_.begin(), closed_stamp_.end(), 0);
    stamp_ = 1;
  }
  using Entry = std::pair<float, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const int s = start.iy * w + start.ix, t = goal.iy * w + goal.ix;
  g_[s] = 0.0f;
  parent_[s] = -1;
  visit_stamp_[s] = stamp_;
  open.emplace(static_cast<float>(octile(goal.ix - start.ix, goal.iy - start.iy)), s);
  while (!open.empty()) {
    const int cur = open.top().second;
    open.pop();
    if (closed_stamp_[cur] == stamp_) continue;
    closed_stamp_[cur] = stamp_;
    ++expanded;
    if (cur == t) break;
    const int cx = cur % w, cy = cur / w;
    for (int k = 0; k < 8; ++k) {
      const int nx = cx + kDx[k], ny = cy + kDy[k];
      if (!traversable(costmap, nx, ny)) continue;
      if (k >= 4 &&
          (!traversable(costmap, cx + kDx[k], cy) || !traversable(costmap, cx, cy + kDy[k]))) {
        continue;  // no corner cutting
      }
      const int nb = ny * w + nx;
      if (closed_stamp_[nb] == stamp_) continue;
      const double step = (k < 4 ? 1.0 : kSqrt2) * stepFactor(costmap.cost(nx, ny));
      const float ng = static_cast<float>(g_[cur] + step);
      if (visit_stamp_[nb] != stamp_ || ng < g_[nb]) {
        visit_stamp_[nb] = stamp_;
        g_[nb] = ng;
        parent_[nb] = cur;
        open.emplace(static_cast<float>(ng + octile(goal.ix - nx, goal.iy - ny)), nb);
      }
    }
  }
  if (closed_stamp_[t] != stamp_) return false;
  out.cells.clear();
  out.g.clear();
  for (int c = t; c != -1; c = parent_[c]) {
    out.cells.push_back(c);
    out.g.push_back(g_[c]);
  }
  std::reverse(out.cells.begin(), out.cells.end());
  std::reverse(out.g.begin(), out.g.end());
  return true;
}

bool AStar::segmentCost(const Costmap& costmap, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        double& cost) const {
  const double h = costmap.resolution();
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * h))));
  cost = 0.0;
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / n);
    const Cell c = costmap.worldToCell(p.x(), p.y());
    if (!traversable(costmap, c.ix, c.iy)) return false;
    if (i > 0) cost += (len / n) / h * stepFactor(costmap.cost(c.ix, c.iy));
  }
  return true;
}

int AStar::assignYaw(const Costmap& costmap, Path2& path, const sim::Pose2& start,
                     const sim::Pose2& goal) const {
  const int n = static_cast<int>(path.size());
  const int K = config_.yaw_bins;
  const double bin = 2.0 * M_PI / K;
  auto binOf = [&](double yaw) {
    int k = static_cast<int>(std::lround(wrapAngle(yaw) / bin));
    return ((k % K) + K) % K;
  };
  // Feasibility per (pose, yaw bin); the rectangle is symmetric under a half turn.
  std::vector<std::uint8_t> free(static_cast<std::size_t>(n) * K, 0);
  std::vector<double> s(n, 0.0);
  for (int i = 1; i < n; ++i) {
    s[i] = s[i - 1] + std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
  }
  const double always_free = costmap.config().footprint.circumscribedRadius() +
                             1.5 * costmap.config().footprint_padding_m + costmap.resolution();
  for (int i = 0; i < n; ++i) {
    if (costmap.distanceAt(path[i].x, path[i].y) > always_free) {
      std::fill_n(free.begin() + static_cast<std::ptrdiff_t>(i) * K, K, 2);
      continue;
    }
    for (int k = 0; k < K / 2; ++k) {
      const sim::Pose2 q{path[i].x, path[i].y, k * bin};
      std::uint8_t v = 0;  // 0 collides, 1 fits tightly, 2 fits comfortably
      if (!costmap.footprintCollides(q)) {
        v = costmap.footprintCollides(q, config_.comfort_padding_m) ? 1 : 2;
      }
      free[static_cast<std::size_t>(i) * K + k] = v;
      free[static_cast<std::size_t>(i) * K + k + K / 2] = v;
    }
  }
  const int ks = binOf(start.yaw), kg = binOf(goal.yaw);
  // The robot stands at the start whatever the map says (noise may mark cells under it).
  for (int d = -1; d <= 1; ++d) free[((ks + d) % K + K) % K] = 2;
  const double total = std::max(s.back(), 1e-9);
  const double dyaw = wrapAngle(goal.yaw - start.yaw);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(static_cast<std::size_t>(n) * K, inf);
  std::vector<int> from(static_cast<std::size_t>(n) * K, -1);
  cost[ks] = 0.0;
  const int M = config_.max_yaw_step_bins;
  int last_reached = 0;
  for (int i = 1; i < n; ++i) {
    const double ds = s[i] - s[i - 1];
    const double interp = start.yaw + dyaw * s[i] / total;
    bool any = false;
    for (int k = 0; k < K; ++k) {
      const std::size_t idx = static_cast<std::size_t>(i) * K + k;
      if (!free[idx]) continue;
      const double follow = config_.yaw_follow_weight * std::abs(wrapAngle(k * bin - interp)) * ds +
                            (free[idx] == 1 ? config_.comfort_weight : 0.0);
      for (int d = -M; d <= M; ++d) {
        const int kp = ((k + d) % K + K) % K;
        const double c = cost[static_cast<std::size_t>(i - 1) * K + kp];
        if (c == inf) continue;
        const double nc = c + std::abs(d) * bin + follow;
        if (nc < cost[idx]) {
          cost[idx] = nc;
          from[idx] = kp;
        }
      }
      any = any || cost[idx] < inf;
    }
    if (!any) return i;
    last_reached = i;
  }
  (void)last_reached;
  // End within one bin of the goal yaw (the last pose is then set to the exact goal yaw).
  int best = -1;
  double best_cost = inf;
  for (int d = -1; d <= 1; ++d) {
    const int k = ((kg + d) % K + K) % K;
    const double c = cost[static_cast<std::size_t>(n - 1) * K + k];
    if (c < best_cost) {
      best_cost = c;
      best = k;
    }
  }
  if (best < 0) return n - 1;
  for (int i = n - 1, k = best; i >= 0; --i) {
    path[i].yaw = wrapAngle(k * bin);
    k = from[static_cast<std::size_t>(i) * K + k];
    if (i > 0 && k < 0) return i;
  }
  path.front().yaw = start.yaw;
  path.back().yaw = goal.yaw;
  return -1;
}

PlanResult AStar::plan(const Costmap& costmap, const sim::Pose2& start, const sim::Pose2& goal) {
  PlanResult result;
  start_cell_ = costmap.worldToCell(start.x, start.y);
  goal_cell_ = costmap.worldToCell(goal.x, goal.y);
  start_xy_ = {start.x, start.y};
  goal_xy_ = {goal.x, goal.y};
  if (!costmap.inBounds(start_cell_.ix, start_cell_.iy)) {
    result.reason = "start_out_of_map";
    return result;
  }
  if (!costmap.inBounds(goal_cell_.ix, goal_cell_.iy)) {
    result.reason = "goal_out_of_map";
    return result;
  }
  if (costmap.footprintCollides(goal)) {
    result.reason = "goal_in_collision";
    return result;
  }
  blocked_.clear();
  const double h = costmap.resolution();
  for (int attempt = 0; attempt <= config_.max_footprint_retries; ++attempt) {
    GridPath grid_path;
    // The start cell itself is always usable: the robot is there.
    if (!search(costmap, start_cell_, goal_cell_, grid_path, result.expanded)) {
      result.reason = attempt == 0 ? "no_path" : "no_feasible_yaw";
      return result;
    }
    // Shortcut smoothing: jump to the farthest cell reachable in a straight line at no more cost.
    std::vector<Eigen::Vector2d> pts;
    const int w = costmap.width();
    auto centre = [&](int c) { return costmap.cellCenter(c % w, c / w); };
    const int m = static_cast<int>(grid_path.cells.size());
    std::vector<Eigen::Vector2d> raw(m);
    for (int i = 0; i < m; ++i) raw[i] = centre(grid_path.cells[i]);
    raw.front() = start_xy_;
    raw.back() = goal_xy_;
    pts.push_back(raw.front());
    int i = 0;
    while (i < m - 1) {
      int best = i + 1;
      for (int j = i + 2; j < m; ++j) {
        double c;
        if (!segmentCost(costmap, raw[i], raw[j], c)) break;
        if (c > (grid_path.g[j] - grid_path.g[i]) + 1e-6) continue;
        best = j;
      }
      pts.push_back(raw[best]);
      i = best;
    }
    // Resample at the configured spacing.
    Path2 path;
    path.push_back({pts.front().x(), pts.front().y(), start.yaw});
    for (std::size_t k = 1; k < pts.size(); ++k) {
      const Eigen::Vector2d a = pts[k - 1], b = pts[k];
      const double len = (b - a).norm();
      const int steps = std::max(1, static_cast<int>(std::ceil(len / config_.sample_spacing_m)));
      for (int q = 1; q <= steps; ++q) {
        const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(q) / steps);
        path.push_back({p.x(), p.y(), 0.0});
      }
    }
    const int bad = assignYaw(costmap, path, start, goal);
    if (bad < 0) {
      result.ok = true;
      result.reason.clear();
      result.length_m = pathLength(path);
      result.path = std::move(path);
      return result;
    }
    // No yaw fits at pose `bad`: forbid a small disc there and search again.
    if (blocked_.empty()) blocked_.assign(static_cast<std::size_t>(w) * costmap.height(), 0);
    const Cell c = costmap.worldToCell(path[bad].x, path[bad].y);
    const int r = std::max(1, static_cast<int>(std::ceil(0.1 / h)));
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const int x = c.ix + dx, y = c.iy + dy;
        if (dx * dx + dy * dy > r * r || !costmap.inBounds(x, y)) continue;
        if (std::abs(x - start_cell_.ix) + std::abs(y - start_cell_.iy) <= 1) continue;
        if (std::abs(x - goal_cell_.ix) + std::abs(y - goal_cell_.iy) <= 1) continue;
        blocked_[static_cast<std::size_t>(y) * w + x] = 1;
      }
    }
    result.reason = "no_feasible_yaw";
  }
  return result;
}

}  // namespace evb::planning
