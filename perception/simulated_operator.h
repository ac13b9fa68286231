// The automatic operator of headless runs: "clicks" a part's init points by projecting them from
// the true pose with pixel noise, charges a reaction time, and can make the mistakes people make.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string_view>
#include <vector>

#include "perception/object_model.h"
#include "sim/types.h"

namespace evb::perception {

/// The mistakes the simulated operator can make.
enum class OperatorFault {
  kNone,
  kWrongOrder,      // two of the points (>= 20 px apart) swapped
  kWrongPart,       // the same corners, but of another part (a decoy, or somewhere else)
  kMissingPoint,    // one point left out
  kFarFromCorners,  // every point 15-40 px away from its corner
};
std::string_view toString(OperatorFault fault);

struct OperatorConfig {
  double pixel_sigma = 2.0;      // Gaussian noise of each click, per axis
  double reaction_time_s = 8.0;  // charged to the run for each request
  double fault_probability = 0.0;
  /// Faults drawn (uniformly) when a fault happens.
  std::vector<OperatorFault> faults = {OperatorFault::kWrongOrder, OperatorFault::kWrongPart,
                                       OperatorFault::kMissingPoint,
                                       OperatorFault::kFarFromCorners};
};

/// Another part in view that a wrong-part click may land on; its true pose in the camera frame.
struct DecoyPart {
  const ObjectModel* model = nullptr;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
};

/// What the operator answered and what it cost.
struct OperatorAnswer {
  std::vector<ImagePoint> points;
  OperatorFault fault = OperatorFault::kNone;
  double reaction_time_s = 0.0;  // the caller adds it to sim time
};

/// Seeded, so a run with the same seed gets the same clicks. Guarantees: with no fault, point i
/// is the projection of init point i (of the symmetric equivalent whose points 1-2 lie nearest
/// to the camera, as the labels ask) plus N(0, sigma^2) noise per axis.
class SimulatedOperator {
 public:
  explicit SimulatedOperator(std::uint64_t seed, OperatorConfig config = {});

  /// Clicks the init points of `model` on the part whose true pose is X_CO_true (the caller
  /// computes it from ground truth), with a fault drawn with the configured probability.
  OperatorAnswer click(const ObjectModel& model, const Eigen::Isometry3d& X_CO_true,
                       const sim::CameraIntrinsics& intrinsics,
                       const std::vector<DecoyPart>& decoys = {});
  /// The same with a given fault (kNone for a clean answer), for tests and benchmarks.
  OperatorAnswer clickWithFault(const ObjectModel& model, const Eigen::Isometry3d& X_CO_true,
                                const sim::CameraIntrinsics& intrinsics, OperatorFault fault,
                                const std::vector<DecoyPart>& decoys = {});

  const OperatorConfig& config() const { return config_; }

  /// The symmetric equivalent of X_CO_true the labels describe (points 1-2 nearest the camera).
  static Eigen::Isometry3d labelledPose(const ObjectModel& model,
                                        const Eigen::Isometry3d& X_CO_true);

 private:
  std::vector<ImagePoint> noisyProjection(const std::vector<Eigen::Vector3d>& p_O,
                                          const Eigen::Isometry3d& X_CO,
                                          const sim::CameraIntrinsics& intrinsics);

  OperatorConfig config_;
  std::mt19937_64 rng_;
};

}  // namespace evb::perception
