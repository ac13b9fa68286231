// Building the World's Simbody model: the robot as prescribed mobilizers from its URDF tree, the
// static scene's colliders, the parts as free bodies with a (disabled) vacuum weld each, then
// gravity, the contact force and the integrator. Called once, in this order, by World::Impl.
#pragma once

#include <vector>

#include "sim/detail/contact_force.h"
#include "sim/detail/robot_links.h"
#include "sim/detail/world_bodies.h"
#include "sim/part_catalog.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"

namespace evb::sim::detail {

struct SimbodyModel;
class BaseDrive;
class ArmMotion;

/// Adds the robot to model: a Planar (x, y, yaw) mobilizer for the base and a Pin per revolute
/// joint, fixed links merged into their parent's body, all with motion prescribed by base and arm
/// (which must outlive model). Fills links (the tree, its bodies, colliders, the cup link).
void buildRobot(const RobotModel& robot, const BaseDrive& base, const ArmMotion& arm,
                SimbodyModel& model, RobotLinks& links);

/// One collider per box of the static scene (per-box centres for the thin-plate rule).
std::vector<StaticCollider> buildStatics(const Scenario& scenario);

/// Adds the scenario's parts to model as Free mobilizers with the catalogue's mass and inertia, and
/// one weld each to the cup's body, disabled until the part is held. catalog must outlive the parts
/// (they point at its classes). Call after buildRobot.
std::vector<PartRuntime> buildParts(const Scenario& scenario, const PartCatalog& catalog,
                                    const RobotLinks& links, SimbodyModel& model);

/// Adds gravity, then the contact force (the forces are summed in this order), realizes the
/// topology and creates the fixed-step integrator with step h_s.
void finishModel(SimbodyModel& model, const ContactSources& contact_sources, double h_s);

}  // namespace evb::sim::detail
