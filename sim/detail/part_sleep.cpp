// When parts wake and when they go to sleep.
#include "sim/detail/part_sleep.h"

#include <algorithm>

namespace evb::sim::detail {

void wakeAround(PartSet& set, const Eigen::AlignedBox3d& region) {
  for (PartRuntime& p : set.parts) {
    if (p.asleep && p.collider.aabbInWorld(p.X_WO, 0.0).intersects(region)) {
      set.wake(p);
    }
  }
}

void PartSleep::wakeNearMovers(PartSet& set,
                               const std::vector<std::pair<int, Collider>>& link_colliders,
                               const std::vector<Eigen::Isometry3d>& X_WL,
                               bool robot_moving) const {
  std::vector<Eigen::AlignedBox3d> movers;
  if (robot_moving) {
    for (const auto& [link, col] : link_colliders)
      movers.push_back(col.aabbInWorld(X_WL[link], 0.01));
  }
  for (std::size_t i = 0; i < set.parts.size(); ++i) {
    const PartRuntime& p = set.parts[i];
    if (p.asleep) continue;
    if (static_cast<int>(i) == set.held || p.v_com_avg.norm() > 2.5 * options_.sleep_speed_mps ||
        p.w_avg.norm() > 10.0 * options_.sleep_speed_mps) {
      movers.push_back(p.collider.aabbInWorld(p.X_WO, 0.01));
    }
  }
  for (PartRuntime& p : set.parts) {
    if (!p.asleep) continue;
    Eigen::AlignedBox3d box = p.collider.aabbInWorld(p.X_WO, 0.0);
    for (const auto& m : movers) {
      if (box.intersects(m)) {
        set.wake(p);
        break;
      }
    }
  }
}

void PartSleep::sleepAtRest(PartSet& set, double h_s) const {
  std::vector<PartRuntime>& parts = set.parts;
  const int held = set.held;
  // An exponential moving average with time constant sleep_average_s (positive: the World checks).
  const double blend = std::min(1.0, h_s / options_.sleep_average_s);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    PartRuntime& p = parts[i];
    if (p.asleep || static_cast<int>(i) == held) continue;
    const Eigen::Vector3d v_com = p.v_WO + p.w_W.cross(p.X_WO.linear() * p.cls->com_O_m);
    p.v_com_avg += blend * (v_com - p.v_com_avg);
    p.w_avg += blend * (p.w_W - p.w_avg);
    const bool slow = p.v_com_avg.norm() < options_.sleep_speed_mps &&
                      p.w_avg.norm() < 10.0 * options_.sleep_speed_mps;
    p.rest_time_s = slow ? p.rest_time_s + h_s : 0.0;
  }
  // A resting part sleeps only with every awake part it touches (a stack sleeps as one island;
  // putting half a stack to sleep would jolt the other half awake again).
  std::vector<int> ready;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const PartRuntime& p = parts[i];
    if (p.asleep || static_cast<int>(i) == held) continue;
    bool lost = p.X_WO.translation().z() < -1.0;  // fell out of the world
    if (p.rest_time_s < options_.sleep_after_s && !lost) continue;
    bool blocked = false;
    Eigen::AlignedBox3d box = p.collider.aabbInWorld(p.X_WO, 0.01);
    for (std::size_t j = 0; j < parts.size() && !blocked && !lost; ++j) {
      const PartRuntime& q = parts[j];
      if (j == i || q.asleep) continue;
      bool q_resting = static_cast<int>(j) != held && q.rest_time_s >= options_.sleep_after_s;
      if (!q_resting && box.intersects(q.collider.aabbInWorld(q.X_WO, 0.01))) blocked = true;
    }
    if (!blocked) ready.push_back(static_cast<int>(i));
  }
  for (int i : ready) {
    PartRuntime& p = parts[i];
    p.asleep = true;
    p.v_WO.setZero();
    p.w_W.setZero();
    set.sim_dirty = true;
  }
}

}  // namespace evb::sim::detail
