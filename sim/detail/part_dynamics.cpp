// Integrating the parts. Fixed-step semi-explicit Euler keeps stepping bit-for-bit deterministic;
// parts at rest are locked, and the World bypasses the integrator entirely when no free part is
// awake, so an idle world costs microseconds per control tick.
#include "sim/detail/part_dynamics.h"

#include <algorithm>
#include <cmath>
#include <exception>

#include "sim/detail/simbody_model.h"
#include "sim/detail/world_log.h"

namespace evb::sim::detail {

PartDynamics::PartDynamics() : model_(std::make_unique<SimbodyModel>()) {}
PartDynamics::~PartDynamics() = default;

void PartDynamics::setWeldFrames(std::size_t weld, const Eigen::Isometry3d& X_B1,
                                 const Eigen::Isometry3d& X_B2) {
  SimTK::Constraint::Weld& w = model_->welds[weld];
  w.setDefaultFrameOnBody1(toSimTK(X_B1));
  w.setDefaultFrameOnBody2(toSimTK(X_B2));
  model_->topology_dirty = true;
}

void PartDynamics::sync(PartSet& set, double now_s) {
  SimbodyModel& model = *model_;
  if (model.topology_dirty) {
    model.system.realizeTopology();
    model.topology_dirty = false;
  }
  SimTK::State s = model.system.getDefaultState();
  s.setTime(now_s);
  model.system.realizeModel(s);
  for (std::size_t i = 0; i < set.parts.size(); ++i) {
    const PartRuntime& p = set.parts[i];
    const SimTK::MobilizedBody& m =
        model.matter.getMobilizedBody(SimTK::MobilizedBodyIndex(p.mobod));
    m.setQToFitTransform(s, toSimTK(p.X_WO));
    m.setUToFitVelocity(s, SimTK::SpatialVec(toVec3(p.w_W), toVec3(p.v_WO)));
    if (p.asleep && static_cast<int>(i) != set.held) m.lock(s, SimTK::Motion::Position);
    if (static_cast<int>(i) == set.held) model.welds[p.weld].enable(s);
  }
  model.system.realize(s, SimTK::Stage::Time);
  model.system.prescribe(s);
  model.system.project(s, 1e-9);
  model.integ->initialize(s);
  model.sim_active = true;
  set.sim_dirty = false;
}

void PartDynamics::integrate(PartSet& set, double t0_s, double t1_s, double h_s) {
  std::vector<PartRuntime>& parts = set.parts;
  const int held = set.held;
  SimbodyModel& model = *model_;
  if (!model.sim_active || set.sim_dirty) sync(set, t0_s);
  // Fast parts (a plate falling into a bin) take micro-steps of at most 1 mm so they cannot
  // jump through a 3 mm plate lying below.
  double vmax = 0.0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!parts[i].asleep && static_cast<int>(i) != held)
      vmax = std::max(vmax, parts[i].v_WO.norm() + 0.3 * parts[i].w_W.norm());
  }
  const int micro_steps = std::clamp(static_cast<int>(std::ceil(vmax * h_s / 0.0005)), 1, 8);
  model.micro_steps = micro_steps;
  bool failed = false;
  try {
    for (int k = 1; k < micro_steps; ++k) model.integ->stepTo(t0_s + h_s * k / micro_steps);
    model.integ->stepTo(t1_s);
  } catch (const std::exception& e) {
    // A prescribed robot driven through parts can squeeze them without bound; rather than
    // abort the run, freeze the awake parts where they were and carry on.
    worldLogger()->warn("sim: integration failed at t={:.3f} s ({}); awake parts frozen", t0_s,
                        e.what());
    failed = true;
  }
  if (failed) {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (static_cast<int>(i) == held) continue;
      parts[i].asleep = true;
      parts[i].v_WO.setZero();
      parts[i].w_W.setZero();
    }
    set.sim_dirty = true;
    model.sim_active = false;
  }
  const SimTK::State& s = model.integ->getState();
  for (std::size_t i = 0; i < parts.size() && !failed; ++i) {
    PartRuntime& p = parts[i];
    if (p.asleep) continue;
    const SimTK::MobilizedBody& m =
        model.matter.getMobilizedBody(SimTK::MobilizedBodyIndex(p.mobod));
    Eigen::Isometry3d X = fromSimTK(m.getBodyTransform(s));
    const SimTK::SpatialVec& V = m.getBodyVelocity(s);
    if (!X.matrix().allFinite() || !std::isfinite(V[0].norm() + V[1].norm())) {
      p.asleep = true;  // keep the last good pose
      p.v_WO.setZero();
      p.w_W.setZero();
      set.sim_dirty = true;
      continue;
    }
    p.X_WO = X;
    p.w_W = fromVec3(V[0]);
    p.v_WO = fromVec3(V[1]);
    p.pose_version++;
  }
}

void PartDynamics::idle() { model_->sim_active = false; }

}  // namespace evb::sim::detail
