// The World's Simbody model. The robot is prescribed motion (Motion::Custom): a real KMR's drive
// and the iiwa's joint servos track their references far better than anything the contact with
// light parts could disturb, and prescribing them costs nothing in the integrator (no stiff servo
// gains, which would shrink the integrator's steps).
#include "sim/detail/world_model_builder.h"

#include <Eigen/Geometry>

#include "sim/detail/arm_motion.h"
#include "sim/detail/base_drive.h"
#include "sim/detail/simbody_model.h"

namespace evb::sim::detail {

namespace {

constexpr double kGravity = 9.81;

/// Prescribed motion of one robot mobilizer: joint -1 is the base (Planar q = yaw, x, y).
class RobotMotion : public SimTK::Motion::Custom::Implementation {
 public:
  RobotMotion(const BaseDrive* base, const ArmMotion* arm, int joint)
      : base_(base), arm_(arm), joint_(joint) {}
  SimTK::Motion::Level getLevel(const SimTK::State&) const override {
    return SimTK::Motion::Position;
  }
  void calcPrescribedPosition(const SimTK::State& s, int, SimTK::Real* q) const override {
    eval(s, q, 0);
  }
  void calcPrescribedPositionDot(const SimTK::State& s, int, SimTK::Real* q) const override {
    eval(s, q, 1);
  }
  void calcPrescribedPositionDotDot(const SimTK::State& s, int, SimTK::Real* q) const override {
    eval(s, q, 2);
  }

 private:
  void eval(const SimTK::State& s, SimTK::Real* out, int order) const {
    double t = s.getTime();
    if (joint_ < 0) {
      double v[3][3];
      base_->segment().eval(t, v[0], v[1], v[2]);
      out[0] = v[order][2];
      out[1] = v[order][0];
      out[2] = v[order][1];
      return;
    }
    double v[3][16];
    arm_->spline().eval(t, v[0], v[1], v[2]);
    out[0] = v[order][joint_];
  }
  const BaseDrive* base_;
  const ArmMotion* arm_;
  int joint_;
};

}  // namespace

void buildRobot(const RobotModel& robot, const BaseDrive& base, const ArmMotion& arm,
                SimbodyModel& model, RobotLinks& out) {
  const auto& links = robot.links();
  const std::size_t n_arm = robot.armJoints().size();
  out.link_parent.assign(links.size(), -1);
  out.link_arm_joint.assign(links.size(), -1);
  out.link_body.assign(links.size(), -1);
  out.X_BodyLink.assign(links.size(), Eigen::Isometry3d::Identity());
  std::vector<int>& link_parent = out.link_parent;
  std::vector<int>& link_arm_joint = out.link_arm_joint;
  std::vector<int>& link_body = out.link_body;
  std::vector<Eigen::Isometry3d>& X_BodyLink = out.X_BodyLink;
  for (std::size_t j = 0; j < n_arm; ++j)
    link_arm_joint[robot.armJointLink(static_cast<int>(j))] = static_cast<int>(j);
  for (std::size_t k = 0; k < links.size(); ++k) {
    link_parent[k] = links[k].parent.empty() ? -1 : robot.linkIndex(links[k].parent);
  }
  // Group links into bodies: the root and each revolute child start a body; fixed links join the
  // parent's body.
  struct BodyAccum {
    double m = 0;
    Eigen::Vector3d first = Eigen::Vector3d::Zero();
    Eigen::Matrix3d I_origin = Eigen::Matrix3d::Zero();
    int parent_body = -1;
    Eigen::Isometry3d X_PF = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d X_BM = Eigen::Isometry3d::Identity();
    int arm_joint = -1;
  };
  std::vector<BodyAccum> bodies;
  for (std::size_t k = 0; k < links.size(); ++k) {
    const RobotLink& l = links[k];
    if (link_parent[k] < 0 || l.joint_type == RobotLink::JointType::kRevolute) {
      BodyAccum b;
      if (link_parent[k] >= 0) {
        if (link_arm_joint[k] < 0) {
          throw ScenarioError(
              robot.urdfPath(), "joint[@name='" + l.joint + "']",
              "revolute joint not listed among the arm joints of " + robot.jsonPath());
        }
        b.parent_body = link_body[link_parent[k]];
        // Rotate z onto the joint axis: Pin mobilizers turn about their frames' common z.
        Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
        R.linear() =
            Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), l.axis).toRotationMatrix();
        b.X_PF = X_BodyLink[link_parent[k]] * l.X_PJ * R;
        b.X_BM = R;
        b.arm_joint = link_arm_joint[k];
      }
      link_body[k] = static_cast<int>(bodies.size());
      X_BodyLink[k] = Eigen::Isometry3d::Identity();
      bodies.push_back(b);
    } else {
      link_body[k] = link_body[link_parent[k]];
      X_BodyLink[k] = X_BodyLink[link_parent[k]] * l.X_PJ;
    }
    BodyAccum& b = bodies[link_body[k]];
    if (l.mass_kg > 0) {
      const Eigen::Isometry3d& X = X_BodyLink[k];
      Eigen::Vector3d c = X * l.com_m;
      Eigen::Matrix3d I = X.linear() * l.inertia_kgm2 * X.linear().transpose();
      b.m += l.mass_kg;
      b.first += l.mass_kg * c;
      b.I_origin +=
          I + l.mass_kg * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    }
  }
  std::vector<SimTK::MobilizedBody>& robot_mobods = model.robot_mobods;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    BodyAccum& b = bodies[i];
    if (b.m <= 0) {  // a massless frame body; prescribed anyway, Simbody just needs mass
      b.m = 0.01;
      b.I_origin = 1e-5 * Eigen::Matrix3d::Identity();
    }
    Eigen::Vector3d com = b.first / b.m;
    const Eigen::Matrix3d& I = b.I_origin;
    SimTK::MassProperties mp(b.m, toVec3(com),
                             SimTK::Inertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)));
    SimTK::Body::Rigid body(mp);
    if (i == 0) {
      SimTK::MobilizedBody::Planar planar(model.matter.Ground(), SimTK::Transform(), body,
                                          SimTK::Transform());
      SimTK::Motion::Custom(planar, new RobotMotion(&base, &arm, -1));
      robot_mobods.push_back(planar);
    } else {
      SimTK::MobilizedBody::Pin pin(robot_mobods[b.parent_body], toSimTK(b.X_PF), body,
                                    toSimTK(b.X_BM));
      SimTK::Motion::Custom(pin, new RobotMotion(&base, &arm, b.arm_joint));
      robot_mobods.push_back(pin);
    }
  }
  out.cup_link = robot.linkIndex(robot.gripper().tool_frame);
  for (std::size_t k = 0; k < links.size(); ++k) {
    if (links[k].collisions.empty()) continue;
    out.link_colliders.emplace_back(static_cast<int>(k),
                                    Collider::fromShapes(links[k].collisions, kSampleSpacing_m));
  }
  out.X_WL.assign(links.size(), Eigen::Isometry3d::Identity());
}

std::vector<StaticCollider> buildStatics(const Scenario& scenario) {
  std::vector<StaticCollider> statics;
  for (const SceneBody& b : staticSceneBodies(scenario)) {
    for (const Shape& s : b.shapes) {  // one collider per box: per-box centres for the thin rule
      StaticCollider c;
      c.collider = Collider::fromShapes({s}, kSampleSpacing_m);
      c.X_WB = b.X_WB;
      c.center_W = b.X_WB * s.X_BS.translation();
      c.aabb = c.collider.aabbInWorld(c.X_WB, 0.0);
      statics.push_back(std::move(c));
    }
  }
  return statics;
}

std::vector<PartRuntime> buildParts(const Scenario& scenario, const PartCatalog& catalog,
                                    const RobotLinks& links, SimbodyModel& model) {
  std::vector<PartRuntime> parts;
  for (const PartSpec& spec : scenario.parts) {
    PartRuntime p;
    p.spec = spec;
    p.cls = &catalog.at(spec.part_class);
    p.collider = Collider::fromShapes(p.cls->shapes(), kSampleSpacing_m);
    p.X_WO = spec.X_WO;
    const Eigen::Matrix3d& Ic = p.cls->inertia_com_kgm2;
    SimTK::Inertia I_com(Ic(0, 0), Ic(1, 1), Ic(2, 2), Ic(0, 1), Ic(0, 2), Ic(1, 2));
    SimTK::Vec3 com = toVec3(p.cls->com_O_m);
    SimTK::MassProperties mp(p.cls->mass_kg, com,
                             I_com + SimTK::Inertia(com, p.cls->mass_kg));  // about O
    SimTK::Body::Rigid body(mp);
    SimTK::MobilizedBody::Free free(model.matter.Ground(), SimTK::Transform(), body,
                                    SimTK::Transform());
    p.mobod = free.getMobilizedBodyIndex();
    SimTK::Constraint::Weld weld(model.robot_mobods[links.link_body[links.cup_link]],
                                 SimTK::Transform(), free, SimTK::Transform());
    weld.setDisabledByDefault(true);
    p.weld = model.welds.size();
    model.welds.push_back(weld);
    parts.push_back(std::move(p));
  }
  return parts;
}

void finishModel(SimbodyModel& model, const ContactSources& contact_sources, double h_s) {
  SimTK::Force::Gravity(model.forces, model.matter, -SimTK::ZAxis, kGravity);
  addContactForce(model, contact_sources);
  model.system.realizeTopology();
  model.integ = std::make_unique<SimTK::SemiExplicitEulerIntegrator>(model.system, h_s);
  model.integ->setAccuracy(1e-3);
  model.integ->setConstraintTolerance(1e-6);
  // Stop exactly at each (micro-)step end, never interpolate.
  model.integ->setAllowInterpolation(false);
}

}  // namespace evb::sim::detail
