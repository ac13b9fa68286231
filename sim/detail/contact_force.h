// The World's compliant contact between awake parts and everything else, as a Simbody
// Force::Custom: the force law on top of the contact points of detail/contact_model.h.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "sim/detail/contact_model.h"

namespace evb::sim::detail {

struct SimbodyModel;
struct PartSet;
struct RobotLinks;
struct ObstacleRuntime;

/// One box of the static scene as a collider, with its own centre for the thin-plate rule.
struct StaticCollider {
  Collider collider;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d aabb;
};

/// What the contact force reads on each evaluation. The pointees belong to World::Impl and outlive
/// the Simbody system that owns the force.
struct ContactSources {
  const PartSet* part_set = nullptr;
  const std::vector<StaticCollider>* statics = nullptr;
  const std::vector<ObstacleRuntime>* obstacles = nullptr;
  const RobotLinks* links = nullptr;
  double h_s = 0.001;  // the World's substep; a contact's integration step is h_s / micro_steps
};

/// Adds the contact force to model's force subsystem.
void addContactForce(SimbodyModel& model, const ContactSources& sources);

}  // namespace evb::sim::detail
