// Laser sweeps: beams in 16-ray packets (neighbouring beams share the origin and nearly the
// direction, so the packets are coherent) against the scene without robot bodies.
#include "sim/laser_scanner.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include "sim/embree_scene.h"
#include "sim/sensors_noise.h"

namespace evb::sim {

LaserScanner::LaserScanner(const LaserScannerOptions& options) : options_(options) {
  if (options_.beams < 2 || !(options_.fov_rad > 0.0) ||
      !(options_.range_max_m > options_.range_min_m)) {
    throw std::invalid_argument("LaserScanner '" + options_.frame +
                                "': needs >= 2 beams, a positive field of view and "
                                "range_max_m > range_min_m");
  }
  const double increment = options_.fov_rad / (options_.beams - 1);
  for (int beam = 0; beam < options_.beams; ++beam) {
    const double angle = -0.5 * options_.fov_rad + beam * increment;
    directions_L_.emplace_back(static_cast<float>(std::cos(angle)),
                               static_cast<float>(std::sin(angle)));
  }
}

LaserScan LaserScanner::scan(const EmbreeScene& scene, const Eigen::Isometry3d& X_WB,
                             double time_s) {
  LaserScan out;
  scan(scene, X_WB, time_s, out);
  return out;
}

void LaserScanner::scan(const EmbreeScene& scene, const Eigen::Isometry3d& X_WB, double time_s,
                        LaserScan& out) {
  const LaserScannerOptions& o = options_;
  const Eigen::Isometry3d X_WL = X_WB * o.X_BL;
  out.frame = o.frame;
  out.time_s = time_s;
  out.angle_min_rad = -0.5 * o.fov_rad;
  out.angle_increment_rad = o.fov_rad / (o.beams - 1);
  out.range_min_m = o.range_min_m;
  out.range_max_m = o.range_max_m;
  out.X_BL = o.X_BL;
  out.X_WL_true = X_WL;
  out.ranges_m.resize(static_cast<std::size_t>(o.beams));

  const Eigen::Vector3f p = X_WL.translation().cast<float>();
  const Eigen::Matrix3f R = X_WL.linear().cast<float>();
  const float range_min = static_cast<float>(o.range_min_m);
  const float range_max = static_cast<float>(o.range_max_m);
  const float sigma = o.noise ? static_cast<float>(o.range_noise_sigma_m) : 0.f;
  GaussianSource gauss(o.seed, mix64(std::hash<std::string>{}(o.frame)), scans_++);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  RTCScene rtc_scene = scene.noRobotScene();
  for (int b0 = 0; b0 < o.beams; b0 += 16) {
    for (int k = 0; k < 16; ++k) {
      const int beam = b0 + k;
      valid[k] = beam < o.beams ? -1 : 0;
      const Eigen::Vector2f& d_L =
          directions_L_[static_cast<std::size_t>(std::min(beam, o.beams - 1))];
      const Eigen::Vector3f d = R.col(0) * d_L.x() + R.col(1) * d_L.y();
      rh.ray.org_x[k] = p.x();
      rh.ray.org_y[k] = p.y();
      rh.ray.org_z[k] = p.z();
      rh.ray.dir_x[k] = d.x();
      rh.ray.dir_y[k] = d.y();
      rh.ray.dir_z[k] = d.z();
      rh.ray.tnear[k] = 0.f;
      rh.ray.tfar[k] = range_max + 1.f;
      rh.ray.time[k] = 0.f;
      rh.ray.mask[k] = 0xFFFFFFFFu;
      rh.ray.id[k] = static_cast<unsigned>(k);
      rh.ray.flags[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, rtc_scene, &context, &rh);
    for (int k = 0; k < 16 && b0 + k < o.beams; ++k) {
      float range = std::numeric_limits<float>::infinity();
      if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
        range = rh.ray.tfar[k];
        if (sigma > 0.f) range += sigma * gauss.next();
        if (range < range_min) {
          range = -std::numeric_limits<float>::infinity();
        } else if (range > range_max) {
          range = std::numeric_limits<float>::infinity();
        }
      }
      out.ranges_m[static_cast<std::size_t>(b0 + k)] = range;
    }
  }
}

}  // namespace evb::sim
