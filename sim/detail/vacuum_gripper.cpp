// The vacuum gripper: when a face seals, where the held part is, and the weld that carries it.
#include "sim/detail/vacuum_gripper.h"

#include <cmath>

#include "sim/detail/part_dynamics.h"
#include "sim/detail/world_log.h"

namespace evb::sim::detail {

void VacuumGripper::tryAttach(const Eigen::Isometry3d& X_WE, const Eigen::Isometry3d& X_BodyCup,
                              PartSet& set, PartDynamics& dynamics) {
  const GripperSpec& g = spec_;
  const Eigen::Vector3d axis = X_WE.linear().col(2), tip = X_WE.translation();
  const double cos_tilt = std::cos(g.max_tilt_deg * M_PI / 180.0);
  for (std::size_t i = 0; i < set.parts.size(); ++i) {
    PartRuntime& p = set.parts[i];
    Eigen::AlignedBox3d box = p.collider.aabbInWorld(p.X_WO, g.contact_tolerance_m + 0.01);
    if (!box.contains(tip)) continue;
    for (const ColliderShape& s : p.collider.shapes) {
      Eigen::Isometry3d X_WS = p.X_WO * s.X_BS;
      for (int ax = 0; ax < 3; ++ax) {
        for (int side : {-1, 1}) {
          Eigen::Vector3d n = side * X_WS.linear().col(ax);
          if (axis.dot(-n) < cos_tilt) continue;  // cup axis must oppose the face normal
          Eigen::Vector3d d = tip - X_WS.translation();
          double height = d.dot(n) - s.half[ax];
          if (std::abs(height) > g.contact_tolerance_m) continue;
          int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
          double margin = 0.5 * g.cup_radius_m;
          if (std::abs(d.dot(X_WS.linear().col(a1))) > s.half[a1] - margin) continue;
          if (std::abs(d.dot(X_WS.linear().col(a2))) > s.half[a2] - margin) continue;
          if (p.cls->mass_kg > g.payload_kg) {
            worldLogger()->info("vacuum: {} ({:.2f} kg) exceeds the payload", p.spec.id,
                                p.cls->mass_kg);
            return;
          }
          attach(static_cast<int>(i), X_WE, X_BodyCup, set, dynamics);
          return;
        }
      }
    }
  }
}

void VacuumGripper::attach(int i, const Eigen::Isometry3d& X_WE, const Eigen::Isometry3d& X_BodyCup,
                           PartSet& set, PartDynamics& dynamics) {
  PartRuntime& p = set.parts[i];
  set.held = i;
  X_EO_held_ = X_WE.inverse() * p.X_WO;
  dynamics.setWeldFrames(p.weld, X_BodyCup, X_EO_held_.inverse());
  set.wake(p);  // also rebuilds the Simbody state with the new weld
  worldLogger()->debug("vacuum: holding {}", p.spec.id);
}

void VacuumGripper::release(PartSet& set) {
  if (set.held < 0) return;
  PartRuntime& p = set.parts[set.held];
  set.held = -1;
  set.wake(p);  // also rebuilds the Simbody state without the weld
  worldLogger()->debug("vacuum: released {}", p.spec.id);
}

void VacuumGripper::carry(PartSet& set, const Eigen::Isometry3d& X_WE, double h_s) const {
  PartRuntime& p = set.parts[set.held];
  Eigen::Isometry3d X_new = X_WE * X_EO_held_;
  p.v_WO = (X_new.translation() - p.X_WO.translation()) / h_s;
  Eigen::AngleAxisd dR(X_new.linear() * p.X_WO.linear().transpose());
  p.w_W = dR.axis() * dR.angle() / h_s;
  p.X_WO = X_new;
  p.pose_version++;
}

}  // namespace evb::sim::detail
