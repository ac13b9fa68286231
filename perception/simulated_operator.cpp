// The simulated operator (headless runs): seeded noisy projections of the true init points.
#include "perception/simulated_operator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "perception/perception_error.h"

namespace evb::perception {

std::string_view toString(OperatorFault fault) {
  switch (fault) {
    case OperatorFault::kNone:
      return "none";
    case OperatorFault::kWrongOrder:
      return "wrong_order";
    case OperatorFault::kWrongPart:
      return "wrong_part";
    case OperatorFault::kMissingPoint:
      return "missing_point";
    case OperatorFault::kFarFromCorners:
      return "far_from_corners";
  }
  return "unknown";
}

SimulatedOperator::SimulatedOperator(std::uint64_t seed, OperatorConfig config)
    : config_(std::move(config)), rng_(seed) {
  if (!(config_.pixel_sigma >= 0.0) || !(config_.reaction_time_s >= 0.0) ||
      !(config_.fault_probability >= 0.0 && config_.fault_probability <= 1.0)) {
    throw PerceptionError(
        "SimulatedOperator: expected pixel_sigma >= 0, reaction_time_s >= 0 and a fault "
        "probability in [0, 1]");
  }
}

Eigen::Isometry3d SimulatedOperator::labelledPose(const ObjectModel& model,
                                                  const Eigen::Isometry3d& X_CO_true) {
  Eigen::Isometry3d best = X_CO_true;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const auto& S : model.symmetries) {
    const Eigen::Isometry3d X = X_CO_true * S;
    const Eigen::Vector3d mid = 0.5 * (X * model.init_points[0].p_O + X * model.init_points[1].p_O);
    if (mid.norm() < best_distance - 1e-9) {
      best_distance = mid.norm();
      best = X;
    }
  }
  return best;
}

std::vector<ImagePoint> SimulatedOperator::noisyProjection(const std::vector<Eigen::Vector3d>& p_O,
                                                           const Eigen::Isometry3d& X_CO,
                                                           const sim::CameraIntrinsics& K) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<ImagePoint> points;
  for (const auto& p : p_O) {
    ImagePoint q = project(K, X_CO * p);
    q.u += config_.pixel_sigma * noise(rng_);
    q.v += config_.pixel_sigma * noise(rng_);
    points.push_back(q);
  }
  return points;
}

OperatorAnswer SimulatedOperator::click(const ObjectModel& model,
                                        const Eigen::Isometry3d& X_CO_true,
                                        const sim::CameraIntrinsics& intrinsics,
                                        const std::vector<DecoyPart>& decoys) {
  OperatorFault fault = OperatorFault::kNone;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Always draw, so the noise sequence does not depend on the fault probability's branch.
  const double draw = unit(rng_);
  const double pick = unit(rng_);
  if (draw < config_.fault_probability && !config_.faults.empty()) {
    const auto i =
        std::min(config_.faults.size() - 1, static_cast<std::size_t>(pick * config_.faults.size()));
    fault = config_.faults[i];
  }
  return clickWithFault(model, X_CO_true, intrinsics, fault, decoys);
}

OperatorAnswer SimulatedOperator::clickWithFault(const ObjectModel& model,
                                                 const Eigen::Isometry3d& X_CO_true,
                                                 const sim::CameraIntrinsics& intrinsics,
                                                 OperatorFault fault,
                                                 const std::vector<DecoyPart>& decoys) {
  OperatorAnswer answer;
  answer.fault = fault;
  answer.reaction_time_s = config_.reaction_time_s;
  std::vector<Eigen::Vector3d> p_O;
  for (const auto& ip : model.init_points) p_O.push_back(ip.p_O);
  Eigen::Isometry3d X_CO = labelledPose(model, X_CO_true);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::size_t n = p_O.size();

  if (fault == OperatorFault::kWrongPart) {
    // The nearest (in the image) part of another class whose corners are all in view.
    const DecoyPart* decoy = nullptr;
    const ImagePoint centre = project(intrinsics, X_CO * model.init_points[0].p_O);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& d : decoys) {
      if (d.model == nullptr || d.model->part_class == model.part_class) continue;
      bool in_view = true;
      for (const auto& ip : d.model->init_points) {
        const Eigen::Vector3d p_C = d.X_CO * ip.p_O;
        const ImagePoint q = project(intrinsics, p_C);
        in_view = in_view && p_C.z() > 0.0 && q.u >= 0 && q.v >= 0 && q.u <= intrinsics.width - 1 &&
                  q.v <= intrinsics.height - 1;
      }
      const ImagePoint q = project(intrinsics, d.X_CO.translation());
      const double distance = std::hypot(q.u - centre.u, q.v - centre.v);
      if (in_view && distance < best) {
        best = distance;
        decoy = &d;
      }
    }
    if (decoy != nullptr) {
      // The corresponding corners of the other part: map the points through the bounding boxes.
      const Eigen::Vector3d size = model.bbox_max_O - model.bbox_min_O;
      const Eigen::Vector3d decoy_size = decoy->model->bbox_max_O - decoy->model->bbox_min_O;
      for (auto& p : p_O) {
        const Eigen::Vector3d t = (p - model.bbox_min_O).cwiseQuotient(size);
        p = decoy->model->bbox_min_O + t.cwiseProduct(decoy_size);
      }
      X_CO = labelledPose(*decoy->model, decoy->X_CO);
    } else {
      // Nothing else in view: the same corners at another place on the tray, 0.12-0.25 m away
      // along the part's plane.
      const double angle = 2.0 * M_PI * unit(rng_);
      const double distance = 0.12 + 0.13 * unit(rng_);
      X_CO = X_CO * Eigen::Translation3d(distance * std::cos(angle), distance * std::sin(angle), 0);
    }
  }
  answer.points = noisyProjection(p_O, X_CO, intrinsics);

  switch (fault) {
    case OperatorFault::kWrongOrder: {
      // Two points that land on different corners (swapping a top corner with the bottom one
      // a few pixels below it is no mistake): at least 20 px apart when such a pair exists.
      std::size_t i = 0, j = 1;
      for (int attempt = 0; attempt < 50; ++attempt) {
        i = static_cast<std::size_t>(unit(rng_) * n) % n;
        j = (i + 1 + static_cast<std::size_t>(unit(rng_) * (n - 1)) % (n - 1)) % n;
        if (std::hypot(answer.points[i].u - answer.points[j].u,
                       answer.points[i].v - answer.points[j].v) >= 20.0) {
          break;
        }
      }
      std::swap(answer.points[i], answer.points[j]);
      break;
    }
    case OperatorFault::kMissingPoint: {
      const auto i = static_cast<std::size_t>(unit(rng_) * n) % n;
      answer.points.erase(answer.points.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
    case OperatorFault::kFarFromCorners:
      for (auto& q : answer.points) {
        const double angle = 2.0 * M_PI * unit(rng_);
        const double distance = 15.0 + 25.0 * unit(rng_);
        q.u += distance * std::cos(angle);
        q.v += distance * std::sin(angle);
      }
      break;
    default:
      break;
  }
  // People click inside the image: clamp, as the browser would.
  for (auto& q : answer.points) {
    q.u = std::clamp(q.u, 0.0, intrinsics.width - 1.0);
    q.v = std::clamp(q.v, 0.0, intrinsics.height - 1.0);
  }
  return answer;
}

}  // namespace evb::perception
