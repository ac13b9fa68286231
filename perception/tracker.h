// The object pose tracker: ViSP's model-based tracker (moving edges, optionally dense depth) on the
// CAD model of a part class, initialised from the operator's clicks, with a calibrated quality
// gate.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "perception/object_model.h"
#include "sim/types.h"

namespace evb::perception {

/// What the tracker made of one request.
enum class Verdict {
  kAccepted,      // the pose passed every check of the quality gate
  kRejected,      // the clicks were well-formed but the pose failed a check (see reason)
  kInvalidInput,  // the clicks themselves were unusable (count, NaN, outside, duplicates)
};
std::string_view toString(Verdict verdict);

/// Thresholds of the quality gate, calibrated on 200 rendered tray views (50 per class, sim's
/// Embree camera, clicks with sigma 2 px) and the same views with wrong clicks; figures from
/// `evb_perception_bench` (tests/bench/perception_bench.cpp), good p99 / wrong p10 in brackets.
struct QualityGate {
  double max_init_residual_px = 12.0;      // clicks vs model at the initial pose (4.4 / 2.0:
                                           // only wrong order fails here, wrong parts fit)
  double max_click_residual_px = 10.0;     // clicks vs model at the tracked pose (6.8 / 29)
  double max_projection_error_deg = 25.0;  // ViSP's mean edge/gradient angle (good p99 8.6)
  double min_valid_edge_share = 0.55;      // valid moving edges / expected sites (good p01 0.87)
  int min_valid_edges = 20;
  double depth_tolerance_m = 0.006;     // plus 3 sigma of the depth noise at that range
  double min_depth_inlier_share = 0.6;  // visible model surface agreeing with depth (p01 0.84)
  double min_grasp_face_cos = 0.1;      // cos of the grasp face normal vs the view ray
};

/// Settings of the tracker itself.
struct TrackerConfig {
  // Dense depth on top of the moving edges (60 views, same clicks): edges alone 0.76 mm /
  // 0.33 deg median, p90 11 mm; edges + depth 0.30 mm / 0.04 deg, p90 1.4 mm, at 9 vs 4 ms CPU.
  // Thin plates and the small bracket need depth to fix their distance.
  bool use_depth = true;
  int me_range_px = 8;  // moving-edge search range; 20 px traps on thin parts' edges
  double me_sample_step_px = 4.0;
  double me_threshold = 1500.0;  // ViSP 3.5 likelihood threshold (unnormalised)
  // ViSP gives a track up when fewer than this share of its moving-edge sites are valid (its
  // default 0.4). The gate judges the result with its own share, so this only guards against
  // tracking nothing: at 0.4 ViSP gave up on some views of the bracket from a person's clicks
  // that, let run, it fits to 0.2-0.4 mm.
  double visp_min_good_edge_ratio = 0.2;
  int track_iterations = 4;     // track() calls on the same frame to converge
  int vvs_max_iterations = 30;  // ViSP's virtual visual servoing iterations inside one track()
  int depth_sampling_step = 8;  // dense depth: at most every n-th pixel in u and v (adaptive)
  QualityGate gate;
};

/// The outcome of one tracking request, accepted or not.
struct TrackResult {
  Verdict verdict = Verdict::kInvalidInput;
  std::string reason;                                           // empty when accepted
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();       // pose of the object in the camera
  Eigen::Isometry3d X_CO_init = Eigen::Isometry3d::Identity();  // pose from the clicks alone
  double init_residual_px = 0.0;   // max over the clicks, at the initial pose
  double click_residual_px = 0.0;  // max over the clicks, at the tracked pose
  double projection_error_deg = 90.0;
  int valid_edges = 0;
  int total_edges = 0;
  double valid_edge_share = 0.0;
  double depth_inlier_share = -1.0;  // -1 when the frame has no depth
  double grasp_face_cos = 0.0;
  double elapsed_ms = 0.0;  // init + convergence + checks, wall clock
  double cpu_ms = 0.0;      // the same in process CPU time (fair on a loaded machine)

  bool accepted() const { return verdict == Verdict::kAccepted; }
};

/// How well the depth image bears out the model's outline at a pose: over each face edge the
/// camera sees (points on the face 1.5-4.5 mm inside the edge), and each narrow face (points on
/// its centre line, found within 3 mm), the share of those points whose depth agrees. A pose
/// shifted across an edge with a depth step by 5 mm agrees on none of them there, however well
/// the rest of the part fits; an edge without a depth step (a plate's 3 mm) always agrees.
struct EdgeDepthAgreement {
  double worst_share = 1.0;  // the least agreeing edge's share
  int edges = 0;             // edges with enough points seen to judge
};

/// Estimates X_CO of a part of a known class from an RGB-D frame and the operator's clicks of the
/// class's init points. Guarantees: never throws on bad clicks or lost tracking (the result says
/// why); an accepted pose passed every check of `QualityGate`. Not thread-safe: one per run.
class Tracker {
 public:
  /// Loads the four class models from models_dir (assets/models); throws PerceptionError.
  explicit Tracker(const std::string& models_dir, TrackerConfig config = {});
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  const ObjectModel& model(sim::PartClass part_class) const;
  const TrackerConfig& config() const;

  /// The model's outline at X_CO against the frame's depth (same tolerance as the gate's depth
  /// check); no edges when the frame has no depth. Not part of QualityGate: the self-initialiser
  /// applies it to its own hypotheses, where no click ties the pose to the part.
  EdgeDepthAgreement edgeDepthAgreement(const sim::RgbdFrame& frame, sim::PartClass part_class,
                                        const Eigen::Isometry3d& X_CO) const;

  /// Checks the clicks alone: the number of init points, finite, inside the image, no two within
  /// 0.5 px (one point clicked twice). Returns an empty string when they are usable, else the
  /// reason.
  std::string validateClicks(const sim::RgbdFrame& frame, sim::PartClass part_class,
                             const std::vector<ImagePoint>& clicks) const;

  /// Initialises from the clicks (point i of the class's init points), tracks a few iterations on
  /// the frame and judges the pose.
  TrackResult track(const sim::RgbdFrame& frame, sim::PartClass part_class,
                    const std::vector<ImagePoint>& clicks);

  /// The frame with the model's visible edges drawn at X_CO (green) and the clicks (numbered):
  /// width * height * 3 RGB bytes.
  std::vector<std::uint8_t> overlayRgb(const sim::RgbdFrame& frame, sim::PartClass part_class,
                                       const Eigen::Isometry3d& X_CO,
                                       const std::vector<ImagePoint>& clicks = {});
  /// The same overlay encoded as PNG bytes.
  std::vector<std::uint8_t> overlayPng(const sim::RgbdFrame& frame, sim::PartClass part_class,
                                       const Eigen::Isometry3d& X_CO,
                                       const std::vector<ImagePoint>& clicks = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The tracked pose in the map frame from the caller's estimate of the camera pose (localisation
/// and forward kinematics, never ground truth): X_WO = X_WC_estimated * X_CO.
inline Eigen::Isometry3d objectPoseInWorld(const Eigen::Isometry3d& X_WC_estimated,
                                           const Eigen::Isometry3d& X_CO) {
  return X_WC_estimated * X_CO;
}

/// Pose error between an estimate and the truth, minimised over the class's symmetries:
/// {translation error m, rotation error rad}.
std::array<double, 2> poseError(const ObjectModel& model, const Eigen::Isometry3d& X_AO_estimated,
                                const Eigen::Isometry3d& X_AO_true);

}  // namespace evb::perception
