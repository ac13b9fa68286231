// Private 2D helpers for validation and scoring: oriented rectangles and their overlap test (SAT).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace evb::sim::detail {

/// A rectangle in the plane: centre, half sizes along its own axes, rotation.
struct Rect2 {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d half = Eigen::Vector2d::Zero();
  double yaw = 0.0;

  std::array<Eigen::Vector2d, 4> corners() const {
    Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
    return {center + half.x() * ax + half.y() * ay, center - half.x() * ax + half.y() * ay,
            center - half.x() * ax - half.y() * ay, center + half.x() * ax - half.y() * ay};
  }
  bool contains(const Eigen::Vector2d& p, double margin = 0.0) const {
    Eigen::Vector2d d = p - center;
    double lx = d.x() * std::cos(yaw) + d.y() * std::sin(yaw);
    double ly = -d.x() * std::sin(yaw) + d.y() * std::cos(yaw);
    return std::abs(lx) <= half.x() + margin && std::abs(ly) <= half.y() + margin;
  }
};

/// Separation between two rectangles along the best separating axis (> 0: apart by at least that
/// much along it; <= 0: they overlap).
inline double rectSeparation(const Rect2& a, const Rect2& b) {
  double best = -1e9;
  const Rect2* rects[2] = {&a, &b};
  auto ca = a.corners(), cb = b.corners();
  for (const Rect2* r : rects) {
    for (int k = 0; k < 2; ++k) {
      double ang = r->yaw + k * M_PI / 2.0;
      Eigen::Vector2d axis(std::cos(ang), std::sin(ang));
      double amin = 1e9, amax = -1e9, bmin = 1e9, bmax = -1e9;
      for (const auto& c : ca) {
        amin = std::min(amin, axis.dot(c));
        amax = std::max(amax, axis.dot(c));
      }
      for (const auto& c : cb) {
        bmin = std::min(bmin, axis.dot(c));
        bmax = std::max(bmax, axis.dot(c));
      }
      best = std::max(best, std::max(bmin - amax, amin - bmax));
    }
  }
  return best;
}

}  // namespace evb::sim::detail
