// The vacuum gripper's rules: with the vacuum on, the first part whose flat face the cup touches
// squarely enough (tilt, seal margin, payload) is welded to the cup; vacuum off releases it. While
// no other part moves, the held part rides on the cup kinematically instead of through Simbody.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/detail/world_bodies.h"
#include "sim/robot_model.h"

namespace evb::sim::detail {

class PartDynamics;

class VacuumGripper {
 public:
  explicit VacuumGripper(const GripperSpec& spec) : spec_(spec) {}

  bool on() const { return vacuum_; }
  void setOn(bool on) { vacuum_ = on; }

  /// With the cup at X_WE (X_BodyCup: the cup link in its Simbody body), welds the first part that
  /// satisfies the rules, if any (logs and gives up if that part is over the payload).
  void tryAttach(const Eigen::Isometry3d& X_WE, const Eigen::Isometry3d& X_BodyCup, PartSet& set,
                 PartDynamics& dynamics);
  /// Lets go of the held part (awake, so it falls); no-op when holding nothing.
  void release(PartSet& set);
  /// Moves the held part with the cup, now at X_WE, over one substep of h_s (velocities by finite
  /// difference): exact while the integrator is not running.
  void carry(PartSet& set, const Eigen::Isometry3d& X_WE, double h_s) const;

 private:
  void attach(int i, const Eigen::Isometry3d& X_WE, const Eigen::Isometry3d& X_BodyCup,
              PartSet& set, PartDynamics& dynamics);

  GripperSpec spec_;
  bool vacuum_ = false;
  Eigen::Isometry3d X_EO_held_ = Eigen::Isometry3d::Identity();  // the held part in the cup frame
};

}  // namespace evb::sim::detail
