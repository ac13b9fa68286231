// sim::Sensors: wiring of the Embree mirror, the camera and the lasers.
#include "sim/sensors.h"

#include <numbers>
#include <stdexcept>

#include "sim/embree_scene.h"

namespace evb::sim {

SensorsOptions SensorsOptions::kmrIiwaDefaults() {
  SensorsOptions options;
  LaserScannerOptions front;
  front.frame = "laser_front";
  front.X_BL = Eigen::Translation3d(0.464, -0.256, 0.117) *
               Eigen::AngleAxisd(-std::numbers::pi / 4, Eigen::Vector3d::UnitZ());
  LaserScannerOptions rear;
  rear.frame = "laser_rear";
  rear.X_BL = Eigen::Translation3d(-0.464, 0.256, 0.117) *
              Eigen::AngleAxisd(3 * std::numbers::pi / 4, Eigen::Vector3d::UnitZ());
  options.lasers = {front, rear};
  return options;
}

SensorsOptions SensorsOptions::fromSpecs(const CameraSpec& camera,
                                         const std::vector<LaserSpec>& lasers, std::uint64_t seed) {
  SensorsOptions options;
  options.seed = seed;
  options.camera.intrinsics = camera.intrinsics;
  options.camera.depth_noise_coeff = camera.depth_noise_coeff;
  for (const LaserSpec& spec : lasers) {
    LaserScannerOptions laser;
    laser.frame = spec.frame;
    laser.beams = spec.beams;
    laser.fov_rad = spec.fov_rad;
    laser.rate_hz = spec.rate_hz;
    laser.range_min_m = spec.range_min_m;
    laser.range_max_m = spec.range_max_m;
    laser.range_noise_sigma_m = spec.range_noise_sigma_m;
    laser.X_BL = spec.X_BL;
    options.lasers.push_back(laser);
  }
  return options;
}

Sensors::Sensors(SensorsOptions options) : scene_(std::make_unique<EmbreeScene>()) {
  options.camera.seed = options.seed;
  camera_ = std::make_unique<RgbdCamera>(options.camera);
  for (LaserScannerOptions& laser : options.lasers) {
    laser.seed = options.seed;
    lasers_.emplace_back(laser);
  }
}

Sensors::~Sensors() = default;

void Sensors::sync(const SceneGeometry& scene) { scene_->sync(scene); }

void Sensors::renderRgbd(const Eigen::Isometry3d& X_WC, double time_s, RgbdFrame& frame,
                         std::vector<std::int32_t>* body_ids) {
  camera_->render(*scene_, X_WC, time_s, frame, body_ids);
}

RgbdFrame Sensors::renderRgbd(const Eigen::Isometry3d& X_WC, double time_s) {
  RgbdFrame frame;
  renderRgbd(X_WC, time_s, frame);
  return frame;
}

void Sensors::scanLaser(std::size_t index, const Eigen::Isometry3d& X_WB, double time_s,
                        LaserScan& out) {
  lasers_.at(index).scan(*scene_, X_WB, time_s, out);
}

std::vector<LaserScan> Sensors::scanLasers(const Eigen::Isometry3d& X_WB, double time_s) {
  std::vector<LaserScan> scans(lasers_.size());
  for (std::size_t i = 0; i < lasers_.size(); ++i) scanLaser(i, X_WB, time_s, scans[i]);
  return scans;
}

}  // namespace evb::sim
