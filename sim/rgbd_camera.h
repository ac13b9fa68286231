// The simulated eye-in-hand RGB-D camera: Embree ray casting in coherent 4x4 packets on a small
// persistent thread pool, Lambertian shading from the workshop's lights with hard shadows (or the
// flat per-triangle shading) and Gaussian depth noise (sigma = 0.001 * z^2 m).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/lighting.h"
#include "sim/types.h"

namespace evb::sim {

class EmbreeScene;

/// Parameters of the RGB-D camera. Noise: depth sigma = depth_noise_coeff * z^2 (Gaussian,
/// deterministic given seed and frame number); depth outside [min_depth_m, max_depth_m] is 0.
/// The lighting changes the colour image only: depth and body ids are the same in every mode.
struct RgbdCameraOptions {
  CameraIntrinsics intrinsics;
  double depth_noise_coeff = 0.001;
  bool noise = true;
  std::uint64_t seed = 1;
  int threads = 0;  // threads rendering a frame (the caller included); 0 = all hardware threads
  Lighting lighting;
  Rgb background{0.55, 0.6, 0.65};  // colour where no surface is hit
};

/// Renders RgbdFrames of an EmbreeScene from a camera pose X_WC (optical frame: x right, y down,
/// z forward). Pixel (u, v) looks along ((u - cx) / fx, (v - cy) / fy, 1) in C, so depth is the
/// hit distance along the optical axis; frames are identical for the same seed and frame number.
class RgbdCamera {
 public:
  /// Throws std::invalid_argument for bad intrinsics or lighting (naming the field).
  explicit RgbdCamera(const RgbdCameraOptions& options = {});
  ~RgbdCamera();
  RgbdCamera(const RgbdCamera&) = delete;
  RgbdCamera& operator=(const RgbdCamera&) = delete;

  /// Renders one frame into `frame` (buffers reused). If `body_ids` is given it receives, per
  /// pixel, the SceneBody::id hit there or -1. Thread-safe only against other cameras.
  void render(const EmbreeScene& scene, const Eigen::Isometry3d& X_WC, double time_s,
              RgbdFrame& frame, std::vector<std::int32_t>* body_ids = nullptr);

  /// Casts the same primary rays with rtcIntersect16 and nothing else (no shading, no noise,
  /// no output): Embree's own throughput on these rays. Returns the number of rays that hit.
  std::size_t traceBare(const EmbreeScene& scene, const Eigen::Isometry3d& X_WC);

  const RgbdCameraOptions& options() const;
  int threadCount() const;
  std::uint64_t framesRendered() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::sim
