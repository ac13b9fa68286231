// The Simbody side of a substep: owns the multibody system (filled by world_model_builder),
// rebuilds its state from the bookkeeping whenever that changed, and integrates the awake parts.
// Pimpl, so that only the .cpp files that build or step the model parse Simbody.h.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <memory>

#include "sim/detail/world_bodies.h"

namespace evb::sim::detail {

struct SimbodyModel;

class PartDynamics {
 public:
  PartDynamics();
  ~PartDynamics();
  PartDynamics(const PartDynamics&) = delete;
  PartDynamics& operator=(const PartDynamics&) = delete;

  SimbodyModel& model() { return *model_; }

  /// Places a part's weld: X_B1 on the cup's body, X_B2 on the part (frames of the hold).
  void setWeldFrames(std::size_t weld, const Eigen::Isometry3d& X_B1,
                     const Eigen::Isometry3d& X_B2);

  /// Integrates the free parts from t0_s to t1_s (one substep of h_s, in micro-steps when fast)
  /// and writes their poses and velocities back into set. If the integration fails, or a part's
  /// state is no longer finite, the parts concerned freeze where they were (asleep).
  void integrate(PartSet& set, double t0_s, double t1_s, double h_s);
  /// No free part this substep: the robot moves without the integrator, whose state goes stale.
  void idle();

 private:
  /// Rebuilds the Simbody state from the bookkeeping (robot, part poses/velocities, sleep locks,
  /// the enabled weld) and (re)initialises the integrator at now_s.
  void sync(PartSet& set, double now_s);

  std::unique_ptr<SimbodyModel> model_;
};

}  // namespace evb::sim::detail
