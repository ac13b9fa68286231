// The Simbody objects behind the World (system, subsystems, robot mobilizers, vacuum welds, the
// integrator) and the Eigen <-> SimTK conversions. Internal: it includes Simbody.h, so only .cpp
// files compiled as C++17 (see sim/CMakeLists.txt) may include it; other headers forward-declare
// SimbodyModel.
#pragma once

#include <Simbody.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

namespace evb::sim::detail {

struct SimbodyModel {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  std::vector<SimTK::MobilizedBody> robot_mobods;  // [0] = base (Planar)
  std::vector<SimTK::Constraint::Weld> welds;      // one per part, enabled only while it is held
  std::unique_ptr<SimTK::SemiExplicitEulerIntegrator> integ;
  bool sim_active = false;      // the integrator holds the current state
  bool topology_dirty = false;  // a weld's frames changed: realize the topology again
  int micro_steps = 1;  // integrator steps per substep (contact friction uses the step size)
};

inline SimTK::Transform toSimTK(const Eigen::Isometry3d& X) {
  SimTK::Mat33 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = X.linear()(i, j);
  return SimTK::Transform(
      SimTK::Rotation(R, true),
      SimTK::Vec3(X.translation().x(), X.translation().y(), X.translation().z()));
}

inline Eigen::Isometry3d fromSimTK(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.linear()(i, j) = X.R().asMat33()(i, j);
    out.translation()[i] = X.p()[i];
  }
  return out;
}

inline SimTK::Vec3 toVec3(const Eigen::Vector3d& v) { return SimTK::Vec3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d fromVec3(const SimTK::Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

}  // namespace evb::sim::detail
