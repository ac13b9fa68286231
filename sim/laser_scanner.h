// A simulated 2D safety laser scanner (SICK S300-like): a fan of horizontal beams from its mounting
// pose on the base, traced through the Embree scene without the robot's own bodies.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::sim {

class EmbreeScene;

/// Parameters of one scanner (defaults: SICK S300 of assets/robot/kmr_iiwa.json); X_BL is its
/// mounting pose in base_link (the URDF's laser joint).
struct LaserScannerOptions {
  std::string frame = "laser_front";
  int beams = 541;
  double fov_rad = 270.0 * 3.14159265358979323846 / 180.0;
  double rate_hz = 12.5;
  double range_min_m = 0.1;
  double range_max_m = 29.0;
  double range_noise_sigma_m = 0.01;
  bool noise = true;
  std::uint64_t seed = 1;
  Eigen::Isometry3d X_BL = Eigen::Isometry3d::Identity();
};

/// Produces LaserScans: beam i at angle -fov/2 + i * fov/(beams-1) about z of L, range = distance
/// to the first static, part or obstacle surface (robot bodies are not seen) plus Gaussian noise.
/// No return within [range_min_m, range_max_m] reads +infinity (ROS REP 117), closer ones
/// -infinity.
class LaserScanner {
 public:
  explicit LaserScanner(const LaserScannerOptions& options = {});

  /// One sweep with the base at X_WB (the scan is taken instantaneously at time_s).
  void scan(const EmbreeScene& scene, const Eigen::Isometry3d& X_WB, double time_s, LaserScan& out);
  LaserScan scan(const EmbreeScene& scene, const Eigen::Isometry3d& X_WB, double time_s);

  const LaserScannerOptions& options() const { return options_; }
  std::uint64_t scansTaken() const { return scans_; }

 private:
  LaserScannerOptions options_;
  std::uint64_t scans_ = 0;
  std::vector<Eigen::Vector2f> directions_L_;  // unit beam directions in the scan plane of L
};

}  // namespace evb::sim
