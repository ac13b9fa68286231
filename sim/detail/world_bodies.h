// The bookkeeping the world's pieces share: each part's runtime state and the part set (which part
// the cup holds, whether Simbody's copy is stale). Plain data, no Simbody: the world's truth
// between integrations, from which the Simbody state is rebuilt whenever it changes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sim/detail/contact_model.h"
#include "sim/part_catalog.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace evb::sim::detail {

/// Spacing of the sample points on the colliders' edges (m): robot links, statics, parts and
/// obstacles alike.
inline constexpr double kSampleSpacing_m = 0.04;

/// One part as the world tracks it.
struct PartRuntime {
  PartSpec spec;
  const PartClassSpec* cls = nullptr;  // into the World's own catalogue copy
  Collider collider;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_WO = Eigen::Vector3d::Zero();  // velocity of O's origin
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();
  bool asleep = true;
  double rest_time_s = 0.0;
  // Velocities averaged over the last few tens of milliseconds (PartSleep): what "at rest" and
  // "moving" are judged by, so that contact chatter (a stack's springs trading momentum back
  // and forth from one millisecond to the next) neither keeps a part awake nor wakes others.
  Eigen::Vector3d v_com_avg = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_avg = Eigen::Vector3d::Zero();
  int mobod = -1;  // SimTK::MobilizedBodyIndex of its Free mobilizer (kept as int: no Simbody)
  std::size_t weld = 0;            // its vacuum weld in SimbodyModel::welds
  int scene_index = -1;            // its body in the published SceneGeometry
  std::uint64_t pose_version = 1;  // bumped whenever X_WO changes
};

/// All parts, the one on the cup, and whether the Simbody state must be rebuilt.
struct PartSet {
  std::vector<PartRuntime> parts;
  int held = -1;  // index of the part welded to the cup; -1: none
  /// The bookkeeping (a part, the hold, the robot's reference) changed since the Simbody state was
  /// built from it: PartDynamics rebuilds it before integrating again.
  bool sim_dirty = true;

  /// Frees p (one of parts) to move again, with its rest clock and averages started afresh; the
  /// Simbody state is rebuilt before the next integration.
  void wake(PartRuntime& p) {
    p.asleep = false;
    p.rest_time_s = 0.0;
    p.v_com_avg.setZero();
    p.w_avg.setZero();
    sim_dirty = true;
  }

  /// True while some part is awake and not held: only then does the integrator run.
  bool anyFreeAwake() const {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i].asleep && static_cast<int>(i) != held) return true;
    }
    return false;
  }

  PartState state(std::size_t i) const {
    const PartRuntime& p = parts[i];
    PartState s;
    s.id = p.spec.id;
    s.part_class = p.spec.part_class;
    s.X_WO = p.X_WO;
    s.v_WO_mps = p.v_WO;
    s.asleep = p.asleep;
    s.held = static_cast<int>(i) == held;
    return s;
  }
};

/// A pose in the floor plane (the base, an obstacle's footprint) as a 3D transform.
inline Eigen::Isometry3d planarPose(double x, double y, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, 0.0);
  return X;
}

}  // namespace evb::sim::detail
