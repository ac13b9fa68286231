// The contact force law. Sample points on every edge are tested against boxes/cylinders
// (detail/contact_model.h); each point is a linear spring-damper scaled so each contact pair has a
// fixed natural frequency, plus velocity-limited Coulomb friction. Simbody's built-in compliant
// contact has no brick-brick or brick-mesh pair, and elastic-foundation meshes need sub-millimetre
// penetration to keep 3 mm plates from tunnelling.
#include "sim/detail/contact_force.h"

#include <algorithm>

#include "sim/detail/obstacle_set.h"
#include "sim/detail/robot_links.h"
#include "sim/detail/simbody_model.h"
#include "sim/detail/world_bodies.h"

namespace evb::sim::detail {

namespace {

// Natural frequency of a contact pair: as stiff as the integration step allows (0.3 / step), at
// most 2000 rad/s; fast parts get micro-steps, so a 3.4 m/s impact sinks less than 2 mm.
constexpr double kMaxContactOmega = 2000.0;
constexpr double kContactZeta = 0.5;  // restitution ~0.2: parts do not bounce out of bins
constexpr double kFriction = 0.5;
constexpr double kMaxDepenetrationSpeed = 1.0;  // m/s
constexpr double kTunnelDepth = 0.003;          // m: deeper than a 3.4 m/s impact sinks

struct BodyKinematics {
  Eigen::Isometry3d X_WB;
  Eigen::Vector3d w, v;  // of the body origin
  Eigen::Vector3d pointVelocity(const Eigen::Vector3d& p) const {
    return v + w.cross(p - X_WB.translation());
  }
};

/// Mass properties of a free body in W, for the effective mass of a contact point.
struct Inertial {
  double inv_m = 0.0;  // 0: immovable (static, prescribed, asleep)
  Eigen::Vector3d com_W = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inv_I_W = Eigen::Matrix3d::Zero();
  double invMass(const Eigen::Vector3d& p, const Eigen::Vector3d& dir) const {
    if (inv_m == 0.0) return 0.0;
    Eigen::Vector3d rn = (p - com_W).cross(dir);
    return inv_m + rn.dot(inv_I_W * rn);
  }
};

Inertial inertialOf(const PartRuntime& p, const Eigen::Isometry3d& X_WO) {
  Inertial in;
  in.inv_m = 1.0 / p.cls->mass_kg;
  in.com_W = X_WO * p.cls->com_O_m;
  Eigen::Matrix3d R = X_WO.linear();
  in.inv_I_W = R * p.cls->inertia_com_kgm2.inverse() * R.transpose();
  return in;
}

class ContactForce : public SimTK::Force::Custom::Implementation {
 public:
  ContactForce(const SimbodyModel* model, const ContactSources& sources)
      : model_(model), src_(sources) {}
  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const override {
    calcContactForces(s, body_forces);
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0.0; }

 private:
  BodyKinematics kinematicsOf(const SimTK::State& s, SimTK::MobilizedBodyIndex i) const {
    const SimTK::MobilizedBody& m = model_->matter.getMobilizedBody(i);
    const SimTK::SpatialVec& V = m.getBodyVelocity(s);
    return {fromSimTK(m.getBodyTransform(s)), fromVec3(V[0]), fromVec3(V[1])};
  }

  // The force law of one contact pair: each point is a spring-damper along the normal whose
  // stiffness and damping come from the effective mass at that point (so a plate hit on a corner
  // is as stable as a module landing flat) shared among the pair's points, plus Coulomb friction
  // limited to what stops the sliding within one step. Stable for explicit 1 ms steps.
  void applyPair(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& F, const PartRuntime& a,
                 const BodyKinematics& ka, const Inertial& ia, const PartRuntime* b,
                 const BodyKinematics* kb, const Inertial* ib,
                 const std::vector<ContactPoint>& pts) const {
    if (pts.empty()) return;
    const double n = static_cast<double>(pts.size());
    const double step = src_.h_s / model_->micro_steps;
    const double omega = std::min(kMaxContactOmega, 0.3 / step);
    // The pair's mass shared among its points; no point stiffer than its own effective mass allows.
    const double m_share =
        (ib && ib->inv_m > 0.0 ? 1.0 / (ia.inv_m + ib->inv_m) : 1.0 / ia.inv_m) / n;
    const SimTK::MobilizedBody& ma =
        model_->matter.getMobilizedBody(SimTK::MobilizedBodyIndex(a.mobod));
    for (const ContactPoint& cp : pts) {
      Eigen::Vector3d v_rel =
          ka.pointVelocity(cp.p_W) - (kb ? kb->pointVelocity(cp.p_W) : Eigen::Vector3d::Zero());
      double inv_mn = ia.invMass(cp.p_W, cp.n_W) + (ib ? ib->invMass(cp.p_W, cp.n_W) : 0.0);
      double m_n = std::min(1.0 / inv_mn, m_share);
      double k = m_n * omega * omega;
      double c = 2.0 * kContactZeta * m_n * omega;
      double vn = v_rel.dot(cp.n_W);
      // Deep squeezes saturate, and the spring stops pushing once the point separates faster than
      // kMaxDepenetrationSpeed (as PhysX's max depenetration velocity). A point deeper than any
      // impact sinks (kTunnelDepth) has tunnelled: its spring may not even give it that speed
      // within one step, or a point found 3 cm deep (an L bracket that fell into a nested one)
      // would gain metres per second in a single step. Two thin parts that tunnelled into each
      // other are pulled apart gently instead of storing the squeeze and throwing a part high.
      double spring = vn < kMaxDepenetrationSpeed ? k * std::min(cp.depth, 0.01) : 0.0;
      if (cp.depth > kTunnelDepth)
        spring = std::min(spring, m_n * std::max(0.0, kMaxDepenetrationSpeed - vn) / step);
      double fn = spring - c * vn;
      if (fn <= 0.0) continue;
      Eigen::Vector3d f = fn * cp.n_W;
      Eigen::Vector3d vt = v_rel - vn * cp.n_W;
      double vt_norm = vt.norm();
      if (vt_norm > 1e-9) {
        Eigen::Vector3d t = vt / vt_norm;
        double m_t =
            std::min(1.0 / (ia.invMass(cp.p_W, t) + (ib ? ib->invMass(cp.p_W, t) : 0.0)), m_share);
        double ft = std::min(kFriction * fn, 0.5 * m_t * vt_norm / step);
        f -= ft * t;
      }
      ma.applyForceToBodyPoint(s, toVec3(ka.X_WB.inverse() * cp.p_W), toVec3(f), F);
      if (b && kb) {
        model_->matter.getMobilizedBody(SimTK::MobilizedBodyIndex(b->mobod))
            .applyForceToBodyPoint(s, toVec3(kb->X_WB.inverse() * cp.p_W), toVec3(-f), F);
      }
    }
  }

  void calcContactForces(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& F) const {
    const std::vector<PartRuntime>& parts = src_.part_set->parts;
    const int held = src_.part_set->held;
    const RobotLinks& links = *src_.links;
    std::vector<ContactPoint> pts;
    // Robot link kinematics (prescribed bodies) once per evaluation.
    std::vector<BodyKinematics> link_kin;
    std::vector<Eigen::AlignedBox3d> link_box;
    link_kin.reserve(links.link_colliders.size());
    for (const auto& [link, col] : links.link_colliders) {
      BodyKinematics kb =
          kinematicsOf(s, model_->robot_mobods[links.link_body[link]].getMobilizedBodyIndex());
      Eigen::Isometry3d X_WL = kb.X_WB * links.X_BodyLink[link];
      link_kin.push_back(
          {X_WL, kb.w, kb.v + kb.w.cross(X_WL.translation() - kb.X_WB.translation())});
      link_box.push_back(col.aabbInWorld(X_WL, 0.0));
    }
    // Every part's pose and bounds once per evaluation.
    std::vector<BodyKinematics> part_kin(parts.size());
    std::vector<Eigen::AlignedBox3d> part_box(parts.size());
    for (std::size_t j = 0; j < parts.size(); ++j) {
      const PartRuntime& b = parts[j];
      bool dynamic = !b.asleep || static_cast<int>(j) == held;
      part_kin[j] = dynamic
                        ? kinematicsOf(s, SimTK::MobilizedBodyIndex(b.mobod))
                        : BodyKinematics{b.X_WO, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
      part_box[j] = b.collider.aabbInWorld(part_kin[j].X_WB, 0.0);
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const PartRuntime& a = parts[i];
      if (a.asleep || static_cast<int>(i) == held) continue;
      const BodyKinematics& ka = part_kin[i];
      Eigen::Vector3d com_a = ka.X_WB * a.cls->com_O_m;
      Eigen::AlignedBox3d box_a = part_box[i];
      box_a.min().array() -= 0.002;
      box_a.max().array() += 0.002;
      const Inertial ia = inertialOf(a, ka.X_WB);
      for (const StaticCollider& st : *src_.statics) {
        if (!box_a.intersects(st.aabb)) continue;
        pts.clear();
        findContacts(a.collider, ka.X_WB, com_a, st.collider, st.X_WB, st.center_W, true, pts);
        applyPair(s, F, a, ka, ia, nullptr, nullptr, nullptr, pts);
      }
      for (const ObstacleRuntime& ob : *src_.obstacles) {
        if (!box_a.intersects(ob.aabb)) continue;
        pts.clear();
        findContacts(a.collider, ka.X_WB, com_a, ob.collider, ob.X_WB, ob.X_WB.translation(), true,
                     pts);
        applyPair(s, F, a, ka, ia, nullptr, nullptr, nullptr, pts);
      }
      for (std::size_t l = 0; l < links.link_colliders.size(); ++l) {
        const Collider& col = links.link_colliders[l].second;
        if (!box_a.intersects(link_box[l])) continue;
        pts.clear();
        findContacts(a.collider, ka.X_WB, com_a, col, link_kin[l].X_WB,
                     link_kin[l].X_WB.translation(), true, pts);
        applyPair(s, F, a, ka, ia, nullptr, &link_kin[l], nullptr, pts);
      }
      for (std::size_t j = 0; j < parts.size(); ++j) {
        if (j == i) continue;
        const PartRuntime& b = parts[j];
        bool b_free = !b.asleep && static_cast<int>(j) != held;
        if (b_free && j < i) continue;  // the pair was handled from b's side
        if (!box_a.intersects(part_box[j])) continue;
        const BodyKinematics& kb = part_kin[j];
        pts.clear();
        findContacts(a.collider, ka.X_WB, com_a, b.collider, kb.X_WB, kb.X_WB * b.cls->com_O_m,
                     true, pts);
        Inertial ib = b_free ? inertialOf(b, kb.X_WB) : Inertial{};
        applyPair(s, F, a, ka, ia, b_free ? &b : nullptr, &kb, &ib, pts);
      }
    }
  }

  const SimbodyModel* model_;
  ContactSources src_;
};

}  // namespace

void addContactForce(SimbodyModel& model, const ContactSources& sources) {
  SimTK::Force::Custom(model.forces, new ContactForce(&model, sources));
}

}  // namespace evb::sim::detail
