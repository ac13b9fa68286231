// sim::Sensors: the robot's simulated sensors (eye-in-hand RGB-D camera and two laser scanners)
// over an Embree mirror of the World's SceneGeometry. No Embree types in this header.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/laser_scanner.h"
#include "sim/rgbd_camera.h"
#include "sim/robot_model.h"
#include "sim/types.h"

namespace evb::sim {

class EmbreeScene;

/// The camera and the lasers; `seed` replaces the seeds inside `camera` and `lasers`.
struct SensorsOptions {
  RgbdCameraOptions camera;
  std::vector<LaserScannerOptions> lasers;
  std::uint64_t seed = 1;

  /// The KMR iiwa of assets/robot/kmr_iiwa.{urdf,json}: 640x480 camera, two SICK S300s at
  /// (0.464, -0.256, 0.117) yaw -45 deg ("laser_front") and (-0.464, 0.256, 0.117) yaw 135 deg
  /// ("laser_rear") in base_link.
  static SensorsOptions kmrIiwaDefaults();
  /// From the robot's specs (RobotModel::camera() and RobotModel::lasers()).
  static SensorsOptions fromSpecs(const CameraSpec& camera, const std::vector<LaserSpec>& lasers,
                                  std::uint64_t seed);
};

/// Owns the Embree mirror and the sensors. Call sync() with the World's SceneGeometry before
/// rendering or scanning: it recommits only the bodies whose pose_version changed. Deterministic:
/// the same scene, poses, seed and call sequence give identical frames and scans.
class Sensors {
 public:
  explicit Sensors(SensorsOptions options = SensorsOptions::kmrIiwaDefaults());
  ~Sensors();
  Sensors(const Sensors&) = delete;
  Sensors& operator=(const Sensors&) = delete;

  /// Mirrors `scene` (cheap when nothing moved).
  void sync(const SceneGeometry& scene);

  /// Renders the camera at X_WC (the optical frame, from the arm's forward kinematics).
  /// body_ids, if given, receives the SceneBody::id seen at each pixel (-1 = none).
  void renderRgbd(const Eigen::Isometry3d& X_WC, double time_s, RgbdFrame& frame,
                  std::vector<std::int32_t>* body_ids = nullptr);
  RgbdFrame renderRgbd(const Eigen::Isometry3d& X_WC, double time_s);

  /// Sweeps laser `index` with the base at X_WB (robot bodies are invisible to it).
  void scanLaser(std::size_t index, const Eigen::Isometry3d& X_WB, double time_s, LaserScan& out);
  /// Every laser, in the order of SensorsOptions::lasers.
  std::vector<LaserScan> scanLasers(const Eigen::Isometry3d& X_WB, double time_s);

  std::size_t laserCount() const { return lasers_.size(); }
  RgbdCamera& camera() { return *camera_; }
  LaserScanner& laser(std::size_t index) { return lasers_.at(index); }
  /// The mirror, for sim-internal users (occupancy map, benchmarks); see sim/embree_scene.h.
  const EmbreeScene& embreeScene() const { return *scene_; }

 private:
  std::unique_ptr<EmbreeScene> scene_;
  std::unique_ptr<RgbdCamera> camera_;
  std::vector<LaserScanner> lasers_;
};

}  // namespace evb::sim
