// The Simbody world. Design (why it looks like this):
// - The robot is prescribed motion (Motion::Custom) on a Simbody tree built from the URDF: a Planar
//   (x, y, yaw) mobilizer for the base and a Pin per revolute joint, fixed links merged into their
//   parent body. A real KMR's drive and the iiwa's joint servos track their references far better
//   than anything the contact with light parts could disturb, and prescribing them costs nothing in
//   the integrator (no stiff servo gains; see DEPENDENCIES.md's Simbody trap). The base reference
//   comes from a velocity controller that ramps to the commanded body velocity within the speed and
//   acceleration limits (1 ms control period); the arm reference is a cubic Hermite spline.
// - Parts are Free mobilizers with the catalogue's mass and inertia. Contact is a Force::Custom:
// sample
//   points on every edge tested against boxes/cylinders (detail/contact_model.h), a linear spring-
//   damper per point scaled so each contact pair has a fixed natural frequency, and
//   velocity-limited Coulomb friction. Simbody's built-in compliant contact has no brick-brick or
//   brick-mesh pair, and elastic-foundation meshes need sub-millimetre penetration to keep 3 mm
//   plates from tunnelling.
// - Fixed-step semi-explicit Euler (1 ms) keeps stepping bit-for-bit deterministic. Parts at rest
// are
//   locked (asleep); when no free part is awake the integrator is bypassed entirely and only the
//   robot kinematics advance, so an idle world costs microseconds per control tick.
// - The vacuum hold is a Constraint::Weld per part (disabled by default) whose frames are set to
// the
//   cup/part relative pose at attachment.
#include "sim/world.h"

#include <Simbody.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "sim/detail/contact_model.h"

namespace evb::sim {

namespace {

constexpr double kGravity = 9.81;
// Natural frequency of a contact pair: as stiff as the integration step allows (0.3 / step), at
// most 2000 rad/s; fast parts get micro-steps, so a 3.4 m/s impact sinks less than 2 mm.
constexpr double kMaxContactOmega = 2000.0;
constexpr double kContactZeta = 0.5;  // restitution ~0.2: parts do not bounce out of bins
constexpr double kFriction = 0.5;
constexpr double kMaxDepenetrationSpeed = 1.0;  // m/s
constexpr double kSampleSpacing = 0.04;         // m between edge sample points

std::shared_ptr<spdlog::logger> logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto existing = spdlog::get("sim");
    return existing ? existing : spdlog::default_logger()->clone("sim");
  }();
  return instance;
}

SimTK::Transform toSimTK(const Eigen::Isometry3d& X) {
  SimTK::Mat33 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = X.linear()(i, j);
  return SimTK::Transform(
      SimTK::Rotation(R, true),
      SimTK::Vec3(X.translation().x(), X.translation().y(), X.translation().z()));
}

Eigen::Isometry3d fromSimTK(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.linear()(i, j) = X.R().asMat33()(i, j);
    out.translation()[i] = X.p()[i];
  }
  return out;
}

SimTK::Vec3 toVec3(const Eigen::Vector3d& v) { return SimTK::Vec3(v.x(), v.y(), v.z()); }
Eigen::Vector3d fromVec3(const SimTK::Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

Eigen::Isometry3d planarPose(double x, double y, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, 0.0);
  return X;
}

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// The arm's reference: a cubic Hermite spline through timed points (absolute sim times).
struct ArmSpline {
  std::vector<double> t;
  std::vector<std::vector<double>> q, v;
  std::vector<double> lower, upper;

  double endTime() const { return t.empty() ? 0.0 : t.back(); }
  void eval(double time, double* qo, double* qdo, double* qddo) const {
    const std::size_t n = q.front().size();
    if (t.size() == 1 || time <= t.front() || time >= t.back()) {
      const auto& qq = time <= t.front() ? q.front() : q.back();
      for (std::size_t j = 0; j < n; ++j) {
        if (qo) qo[j] = qq[j];
        if (qdo) qdo[j] = 0.0;
        if (qddo) qddo[j] = 0.0;
      }
      return;
    }
    std::size_t k = std::upper_bound(t.begin(), t.end(), time) - t.begin() - 1;
    double h = t[k + 1] - t[k], s = (time - t[k]) / h;
    double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
    double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    double d00 = (6 * s * s - 6 * s) / h, d10 = 3 * s * s - 4 * s + 1,
           d01 = (-6 * s * s + 6 * s) / h, d11 = 3 * s * s - 2 * s;
    double e00 = (12 * s - 6) / (h * h), e10 = (6 * s - 4) / h, e01 = (-12 * s + 6) / (h * h),
           e11 = (6 * s - 2) / h;
    for (std::size_t j = 0; j < n; ++j) {
      double p0 = q[k][j], p1 = q[k + 1][j], m0 = v[k][j] * h, m1 = v[k + 1][j] * h;
      double pos = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
      double vel = d00 * p0 + d10 * m0 / h + d01 * p1 + d11 * m1 / h;
      double acc = e00 * p0 + e10 * m0 / h + e01 * p1 + e11 * m1 / h;
      if (pos < lower[j] || pos > upper[j]) {  // joint limits are hard stops
        pos = std::clamp(pos, lower[j], upper[j]);
        vel = acc = 0.0;
      }
      if (qo) qo[j] = pos;
      if (qdo) qdo[j] = vel;
      if (qddo) qddo[j] = acc;
    }
  }
};

/// The base's reference over one control period: constant world-frame acceleration.
struct BaseSegment {
  double t0 = 0.0;
  double p0[3] = {0, 0, 0};  // x, y, yaw
  double v0[3] = {0, 0, 0};  // world-frame vx, vy, yaw rate
  double a[3] = {0, 0, 0};
  void eval(double t, double* q, double* qd, double* qdd) const {
    double tau = t - t0;
    for (int i = 0; i < 3; ++i) {
      if (q) q[i] = p0[i] + v0[i] * tau + 0.5 * a[i] * tau * tau;
      if (qd) qd[i] = v0[i] + a[i] * tau;
      if (qdd) qdd[i] = a[i];
    }
  }
};

struct PartRuntime {
  PartSpec spec;
  const PartClassSpec* cls = nullptr;
  detail::Collider collider;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_WO = Eigen::Vector3d::Zero();  // velocity of O's origin
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();
  bool asleep = true;
  double rest_time_s = 0.0;
  SimTK::MobilizedBodyIndex mobod;
  std::size_t weld = 0;
  int scene_index = -1;
  std::uint64_t pose_version = 1;
};

struct StaticCollider {
  detail::Collider collider;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d aabb;
};

struct ObstacleRuntime {
  ObstacleState state;
  detail::Collider collider;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::AlignedBox3d aabb;
  std::uint64_t pose_version = 1;
};

std::vector<Shape> obstacleShapes(const ObstacleShapeSpec& spec) {
  Shape s;
  s.X_BS = Eigen::Isometry3d::Identity();
  s.X_BS.translation() = Eigen::Vector3d(0, 0, 0.5 * spec.size_m.z());
  s.color = Rgb{0.9f, 0.75f, 0.1f};
  if (spec.kind == ObstacleShapeSpec::Kind::kBox) {
    s.kind = Shape::Kind::kBox;
    s.half_extents_m = 0.5 * spec.size_m;
  } else {
    s.kind = Shape::Kind::kCylinder;
    s.radius_m = 0.5 * spec.size_m.x();
    s.length_m = spec.size_m.z();
  }
  return {s};
}

}  // namespace

struct World::Impl {
  Scenario scenario;
  RobotModel robot;
  PartCatalog catalog;
  WorldOptions options;
  std::uint64_t seed;
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};

  // --- time -----------------------------------------------------------------------------------
  double h = 0.001;
  std::int64_t n_steps = 0;
  double target_time = 0.0;
  std::uint64_t substeps = 0;
  double now() const { return static_cast<double>(n_steps) * h; }

  // --- robot ----------------------------------------------------------------------------------
  BaseVelocity cmd;
  double base_pose[3] = {0, 0, 0};
  double base_vel_W[3] = {0, 0, 0};
  BaseSegment base_seg;
  Pose2 odom;
  ArmSpline arm;
  std::size_t n_arm = 7;
  std::vector<int> link_parent;               // per URDF link
  std::vector<int> link_arm_joint;            // arm joint index or -1
  std::vector<int> link_body;                 // index into robot_mobods
  std::vector<Eigen::Isometry3d> X_BodyLink;  // link frame in its Simbody body
  std::vector<Eigen::Isometry3d> X_WL;        // cache
  std::int64_t X_WL_step = -1;
  int cup_link = -1;
  std::vector<std::pair<int, detail::Collider>> link_colliders;

  // --- vacuum ---------------------------------------------------------------------------------
  bool vacuum = false;
  int held = -1;
  Eigen::Isometry3d X_EO_held = Eigen::Isometry3d::Identity();

  // --- parts, statics, obstacles ------------------------------------------------------------
  std::vector<PartRuntime> parts;
  std::vector<StaticCollider> statics;
  std::vector<ObstacleRuntime> obstacles;
  int next_obstacle_id = 1;
  int next_scene_id = 0;

  // --- scene geometry -------------------------------------------------------------------------
  SceneGeometry scene;
  std::size_t n_static_scene = 0;
  std::vector<int> robot_scene_link;  // scene body k (after statics) -> link index

  // --- Simbody --------------------------------------------------------------------------------
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  std::vector<SimTK::MobilizedBody> robot_mobods;  // [0] = base (Planar)
  std::vector<SimTK::Constraint::Weld> welds;
  std::unique_ptr<SimTK::SemiExplicitEulerIntegrator> integ;
  bool sim_active = false;  // the integrator holds the current state
  bool sim_dirty = true;    // bookkeeping changed: rebuild the Simbody state before integrating
  bool topology_dirty = false;
  int micro_steps = 1;  // integrator steps per substep (contact friction uses the step size)

  Impl(const Scenario& s, const RobotModel& r, const PartCatalog& c, std::uint64_t sd,
       const WorldOptions& o)
      : scenario(s), robot(r), catalog(c), options(o), seed(sd), rng(sd) {
    h = options.max_substep_s;
    if (!(h > 0.0 && h <= 0.01))
      throw std::invalid_argument("WorldOptions::max_substep_s out of range");
    buildRobot();
    buildStatics();
    buildParts();
    SimTK::Force::Gravity(forces, matter, -SimTK::ZAxis, kGravity);
    SimTK::Force::Custom(forces, new ContactForce(this));
    system.realizeTopology();
    integ = std::make_unique<SimTK::SemiExplicitEulerIntegrator>(system, h);
    integ->setAccuracy(1e-3);
    integ->setConstraintTolerance(1e-6);
    integ->setAllowInterpolation(
        false);  // stop exactly at each (micro-)step end, never interpolate
    setBasePose(scenario.start_pose);
    setArmPositions(robot.armHome());
    buildScene();
  }

  // ================================================================================ building ===
  void buildRobot() {
    const auto& links = robot.links();
    n_arm = robot.armJoints().size();
    link_parent.assign(links.size(), -1);
    link_arm_joint.assign(links.size(), -1);
    link_body.assign(links.size(), -1);
    X_BodyLink.assign(links.size(), Eigen::Isometry3d::Identity());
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
          R.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), l.axis)
                           .toRotationMatrix();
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
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      BodyAccum& b = bodies[i];
      if (b.m <= 0) {  // a massless frame body; prescribed anyway, Simbody just needs mass
        b.m = 0.01;
        b.I_origin = 1e-5 * Eigen::Matrix3d::Identity();
      }
      Eigen::Vector3d com = b.first / b.m;
      const Eigen::Matrix3d& I = b.I_origin;
      SimTK::MassProperties mp(
          b.m, toVec3(com), SimTK::Inertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)));
      SimTK::Body::Rigid body(mp);
      if (i == 0) {
        SimTK::MobilizedBody::Planar base(matter.Ground(), SimTK::Transform(), body,
                                          SimTK::Transform());
        SimTK::Motion::Custom(base, new RobotMotion(this, -1));
        robot_mobods.push_back(base);
      } else {
        SimTK::MobilizedBody::Pin pin(robot_mobods[b.parent_body], toSimTK(b.X_PF), body,
                                      toSimTK(b.X_BM));
        SimTK::Motion::Custom(pin, new RobotMotion(this, b.arm_joint));
        robot_mobods.push_back(pin);
      }
    }
    cup_link = robot.linkIndex(robot.gripper().tool_frame);
    for (std::size_t k = 0; k < links.size(); ++k) {
      if (links[k].collisions.empty()) continue;
      link_colliders.emplace_back(
          static_cast<int>(k), detail::Collider::fromShapes(links[k].collisions, kSampleSpacing));
    }
    X_WL.assign(links.size(), Eigen::Isometry3d::Identity());
  }

  void buildStatics() {
    for (const SceneBody& b : staticSceneBodies(scenario)) {
      for (const Shape& s : b.shapes) {  // one collider per box: per-box centres for the thin rule
        StaticCollider c;
        c.collider = detail::Collider::fromShapes({s}, kSampleSpacing);
        c.X_WB = b.X_WB;
        c.center_W = b.X_WB * s.X_BS.translation();
        c.aabb = c.collider.aabbInWorld(c.X_WB, 0.0);
        statics.push_back(std::move(c));
      }
    }
  }

  void buildParts() {
    for (const PartSpec& spec : scenario.parts) {
      PartRuntime p;
      p.spec = spec;
      p.cls = &catalog.at(spec.part_class);
      p.collider = detail::Collider::fromShapes(p.cls->shapes(), kSampleSpacing);
      p.X_WO = spec.X_WO;
      const Eigen::Matrix3d& Ic = p.cls->inertia_com_kgm2;
      SimTK::Inertia I_com(Ic(0, 0), Ic(1, 1), Ic(2, 2), Ic(0, 1), Ic(0, 2), Ic(1, 2));
      SimTK::Vec3 com = toVec3(p.cls->com_O_m);
      SimTK::MassProperties mp(p.cls->mass_kg, com,
                               I_com + SimTK::Inertia(com, p.cls->mass_kg));  // about O
      SimTK::Body::Rigid body(mp);
      SimTK::MobilizedBody::Free free(matter.Ground(), SimTK::Transform(), body,
                                      SimTK::Transform());
      p.mobod = free.getMobilizedBodyIndex();
      SimTK::Constraint::Weld weld(robot_mobods[link_body[cup_link]], SimTK::Transform(), free,
                                   SimTK::Transform());
      weld.setDisabledByDefault(true);
      p.weld = welds.size();
      welds.push_back(weld);
      parts.push_back(std::move(p));
    }
  }

  void buildScene() {
    scene.bodies = staticSceneBodies(scenario);
    n_static_scene = scene.bodies.size();
    next_scene_id = static_cast<int>(scene.bodies.size());
    const auto& links = robot.links();
    for (std::size_t k = 0; k < links.size(); ++k) {
      if (links[k].visuals.empty()) continue;
      SceneBody b;
      b.id = next_scene_id++;
      b.name = links[k].name;
      b.kind = BodyKind::kRobot;
      b.shapes = links[k].visuals;
      b.pose_version = 0;
      robot_scene_link.push_back(static_cast<int>(k));
      scene.bodies.push_back(std::move(b));
    }
    for (PartRuntime& p : parts) {
      SceneBody b;
      b.id = next_scene_id++;
      b.name = p.spec.id;
      b.kind = BodyKind::kPart;
      b.shapes = p.cls->shapes();
      b.X_WB = p.X_WO;
      b.pose_version = 1;
      p.scene_index = static_cast<int>(scene.bodies.size());
      scene.bodies.push_back(std::move(b));
    }
    scene.structure_version = 1;
  }

  // ========================================================================== Simbody glue ===
  /// Prescribed motion of one robot mobilizer: joint -1 is the base (Planar q = yaw, x, y).
  class RobotMotion : public SimTK::Motion::Custom::Implementation {
   public:
    RobotMotion(Impl* w, int joint) : w_(w), joint_(joint) {}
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
        w_->base_seg.eval(t, v[0], v[1], v[2]);
        out[0] = v[order][2];
        out[1] = v[order][0];
        out[2] = v[order][1];
        return;
      }
      double v[3][16];
      w_->arm.eval(t, v[0], v[1], v[2]);
      out[0] = v[order][joint_];
    }
    Impl* w_;
    int joint_;
  };

  /// Compliant contact between awake parts and everything else (see the file comment).
  class ContactForce : public SimTK::Force::Custom::Implementation {
   public:
    explicit ContactForce(Impl* w) : w_(w) {}
    void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                   SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const override {
      w_->calcContactForces(s, body_forces);
    }
    SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0.0; }

   private:
    Impl* w_;
  };

  struct BodyKinematics {
    Eigen::Isometry3d X_WB;
    Eigen::Vector3d w, v;  // of the body origin
    Eigen::Vector3d pointVelocity(const Eigen::Vector3d& p) const {
      return v + w.cross(p - X_WB.translation());
    }
  };

  BodyKinematics kinematicsOf(const SimTK::State& s, SimTK::MobilizedBodyIndex i) const {
    const SimTK::MobilizedBody& m = matter.getMobilizedBody(i);
    const SimTK::SpatialVec& V = m.getBodyVelocity(s);
    return {fromSimTK(m.getBodyTransform(s)), fromVec3(V[0]), fromVec3(V[1])};
  }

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

  Inertial inertialOf(const PartRuntime& p, const Eigen::Isometry3d& X_WO) const {
    Inertial in;
    in.inv_m = 1.0 / p.cls->mass_kg;
    in.com_W = X_WO * p.cls->com_O_m;
    Eigen::Matrix3d R = X_WO.linear();
    in.inv_I_W = R * p.cls->inertia_com_kgm2.inverse() * R.transpose();
    return in;
  }

  // The force law of one contact pair: each point is a spring-damper along the normal whose
  // stiffness and damping come from the effective mass at that point (so a plate hit on a corner
  // is as stable as a module landing flat) shared among the pair's points, plus Coulomb friction
  // limited to what stops the sliding within one step. Stable for explicit 1 ms steps.
  void applyPair(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& F, const PartRuntime& a,
                 const BodyKinematics& ka, const Inertial& ia, const PartRuntime* b,
                 const BodyKinematics* kb, const Inertial* ib,
                 const std::vector<detail::ContactPoint>& pts) const {
    if (pts.empty()) return;
    const double n = static_cast<double>(pts.size());
    const double step = h / micro_steps;
    const double omega = std::min(kMaxContactOmega, 0.3 / step);
    // The pair's mass shared among its points; no point stiffer than its own effective mass allows.
    const double m_share =
        (ib && ib->inv_m > 0.0 ? 1.0 / (ia.inv_m + ib->inv_m) : 1.0 / ia.inv_m) / n;
    const SimTK::MobilizedBody& ma = matter.getMobilizedBody(a.mobod);
    for (const detail::ContactPoint& cp : pts) {
      Eigen::Vector3d v_rel =
          ka.pointVelocity(cp.p_W) - (kb ? kb->pointVelocity(cp.p_W) : Eigen::Vector3d::Zero());
      double inv_mn = ia.invMass(cp.p_W, cp.n_W) + (ib ? ib->invMass(cp.p_W, cp.n_W) : 0.0);
      double m_n = std::min(1.0 / inv_mn, m_share);
      double k = m_n * omega * omega;
      double c = 2.0 * kContactZeta * m_n * omega;
      double vn = v_rel.dot(cp.n_W);
      // Deep squeezes saturate, and the spring stops pushing once the point separates faster than
      // kMaxDepenetrationSpeed (as PhysX's max depenetration velocity): two thin parts that
      // tunnelled into each other (interlocked L brackets) are pulled apart gently instead of
      // storing the squeeze and throwing a part metres high.
      const double spring = vn < kMaxDepenetrationSpeed ? k * std::min(cp.depth, 0.01) : 0.0;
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
        matter.getMobilizedBody(b->mobod).applyForceToBodyPoint(
            s, toVec3(kb->X_WB.inverse() * cp.p_W), toVec3(-f), F);
      }
    }
  }

  void calcContactForces(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& F) const {
    std::vector<detail::ContactPoint> pts;
    // Robot link kinematics (prescribed bodies) once per evaluation.
    std::vector<BodyKinematics> link_kin;
    std::vector<Eigen::AlignedBox3d> link_box;
    link_kin.reserve(link_colliders.size());
    for (const auto& [link, col] : link_colliders) {
      BodyKinematics kb = kinematicsOf(s, robot_mobods[link_body[link]].getMobilizedBodyIndex());
      Eigen::Isometry3d X_WL_ = kb.X_WB * X_BodyLink[link];
      link_kin.push_back(
          {X_WL_, kb.w, kb.v + kb.w.cross(X_WL_.translation() - kb.X_WB.translation())});
      link_box.push_back(col.aabbInWorld(X_WL_, 0.0));
    }
    // Every part's pose and bounds once per evaluation.
    std::vector<BodyKinematics> part_kin(parts.size());
    std::vector<Eigen::AlignedBox3d> part_box(parts.size());
    for (std::size_t j = 0; j < parts.size(); ++j) {
      const PartRuntime& b = parts[j];
      bool dynamic = !b.asleep || static_cast<int>(j) == held;
      part_kin[j] = dynamic
                        ? kinematicsOf(s, b.mobod)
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
      for (const StaticCollider& st : statics) {
        if (!box_a.intersects(st.aabb)) continue;
        pts.clear();
        detail::findContacts(a.collider, ka.X_WB, com_a, st.collider, st.X_WB, st.center_W, true,
                             pts);
        applyPair(s, F, a, ka, ia, nullptr, nullptr, nullptr, pts);
      }
      for (const ObstacleRuntime& ob : obstacles) {
        if (!box_a.intersects(ob.aabb)) continue;
        pts.clear();
        detail::findContacts(a.collider, ka.X_WB, com_a, ob.collider, ob.X_WB,
                             ob.X_WB.translation(), true, pts);
        applyPair(s, F, a, ka, ia, nullptr, nullptr, nullptr, pts);
      }
      for (std::size_t l = 0; l < link_colliders.size(); ++l) {
        const detail::Collider& col = link_colliders[l].second;
        if (!box_a.intersects(link_box[l])) continue;
        pts.clear();
        detail::findContacts(a.collider, ka.X_WB, com_a, col, link_kin[l].X_WB,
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
        detail::findContacts(a.collider, ka.X_WB, com_a, b.collider, kb.X_WB,
                             kb.X_WB * b.cls->com_O_m, true, pts);
        Inertial ib = b_free ? inertialOf(b, kb.X_WB) : Inertial{};
        applyPair(s, F, a, ka, ia, b_free ? &b : nullptr, &kb, &ib, pts);
      }
    }
  }

  /// Rebuilds the Simbody state from the bookkeeping (robot, part poses/velocities, sleep locks,
  /// the enabled weld) and (re)initialises the integrator at the current time.
  void syncSimbody() {
    if (topology_dirty) {
      system.realizeTopology();
      topology_dirty = false;
    }
    SimTK::State s = system.getDefaultState();
    s.setTime(now());
    system.realizeModel(s);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const PartRuntime& p = parts[i];
      const SimTK::MobilizedBody& m = matter.getMobilizedBody(p.mobod);
      m.setQToFitTransform(s, toSimTK(p.X_WO));
      m.setUToFitVelocity(s, SimTK::SpatialVec(toVec3(p.w_W), toVec3(p.v_WO)));
      if (p.asleep && static_cast<int>(i) != held) m.lock(s, SimTK::Motion::Position);
      if (static_cast<int>(i) == held) welds[p.weld].enable(s);
    }
    system.realize(s, SimTK::Stage::Time);
    system.prescribe(s);
    system.project(s, 1e-9);
    integ->initialize(s);
    sim_active = true;
    sim_dirty = false;
  }

  // ================================================================================ robot ===
  void setBasePose(const Pose2& p) {
    base_pose[0] = p.x;
    base_pose[1] = p.y;
    base_pose[2] = p.yaw;
    for (double& v : base_vel_W) v = 0.0;
    base_seg = BaseSegment{};
    base_seg.t0 = now();
    for (int i = 0; i < 3; ++i) base_seg.p0[i] = base_pose[i];
    odom = p;
    sim_dirty = true;
    X_WL_step = -1;
  }

  void setArmPositions(const std::vector<double>& q) {
    if (q.size() != n_arm)
      throw std::invalid_argument("setArmPositions: expected " + std::to_string(n_arm) +
                                  " joint values");
    arm = ArmSpline{};
    arm.lower = robot.armLower();
    arm.upper = robot.armUpper();
    std::vector<double> qc(n_arm);
    for (std::size_t j = 0; j < n_arm; ++j) qc[j] = std::clamp(q[j], arm.lower[j], arm.upper[j]);
    arm.t = {now()};
    arm.q = {qc};
    arm.v = {std::vector<double>(n_arm, 0.0)};
    sim_dirty = true;
    X_WL_step = -1;
  }

  std::vector<double> armAt(double t, int order) const {
    std::vector<double> v[3] = {std::vector<double>(n_arm), std::vector<double>(n_arm),
                                std::vector<double>(n_arm)};
    arm.eval(t, v[0].data(), v[1].data(), v[2].data());
    return v[order];
  }

  void setArmTrajectory(const JointTrajectory& tr) {
    const std::size_t n = tr.times_s.size();
    if (n == 0 || tr.positions_rad.size() != n)
      throw std::invalid_argument(
          "setArmTrajectory: times and positions differ in length or are empty");
    if (!tr.velocities_radps.empty() && tr.velocities_radps.size() != n)
      throw std::invalid_argument("setArmTrajectory: velocities must be empty or one per point");
    for (std::size_t i = 0; i < n; ++i) {
      if (tr.positions_rad[i].size() != n_arm)
        throw std::invalid_argument("setArmTrajectory: point " + std::to_string(i) +
                                    " has the wrong number of joints");
      if (!tr.velocities_radps.empty() && tr.velocities_radps[i].size() != n_arm)
        throw std::invalid_argument("setArmTrajectory: velocity " + std::to_string(i) +
                                    " has the wrong number of joints");
      if (i > 0 && !(tr.times_s[i] > tr.times_s[i - 1]))
        throw std::invalid_argument("setArmTrajectory: times must increase strictly");
      if (tr.times_s[i] < 0.0) throw std::invalid_argument("setArmTrajectory: negative time");
    }
    const double t0 = now();
    ArmSpline s;
    s.lower = robot.armLower();
    s.upper = robot.armUpper();
    if (tr.times_s[0] > 1e-9) {  // start from where the arm is now
      s.t.push_back(t0);
      s.q.push_back(armAt(t0, 0));
      s.v.push_back(armAt(t0, 1));
    }
    for (std::size_t i = 0; i < n; ++i) {
      s.t.push_back(t0 + tr.times_s[i]);
      std::vector<double> q = tr.positions_rad[i];
      for (std::size_t j = 0; j < n_arm; ++j) q[j] = std::clamp(q[j], s.lower[j], s.upper[j]);
      s.q.push_back(q);
    }
    const std::size_t m = s.t.size();
    const std::size_t offset = m - n;  // 1 when the current position was prepended
    s.v.resize(m);
    for (std::size_t i = offset; i < m; ++i) {
      if (!tr.velocities_radps.empty()) {
        s.v[i] = tr.velocities_radps[i - offset];
      } else if (i == 0 || i + 1 == m) {
        s.v[i] = std::vector<double>(n_arm, 0.0);  // rest at both ends
      } else {
        s.v[i].resize(n_arm);
        for (std::size_t j = 0; j < n_arm; ++j) {
          s.v[i][j] = (s.q[i + 1][j] - s.q[i - 1][j]) / (s.t[i + 1] - s.t[i - 1]);
        }
      }
    }
    auto cur = armAt(t0, 0);
    if (offset == 0) {
      double jump = 0;
      for (std::size_t j = 0; j < n_arm; ++j) jump = std::max(jump, std::abs(cur[j] - s.q[0][j]));
      if (jump > 1e-3)
        logger()->warn("arm trajectory starts {:.4f} rad away from the current position", jump);
    }
    auto vmax = robot.armMaxVelocity();
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t j = 0; j < n_arm; ++j) {
        if (std::abs(s.v[i][j]) > vmax[j] * 1.001) {
          logger()->warn(
              "arm trajectory point {} joint {} velocity {:.3f} exceeds the limit {:.3f}", i, j + 1,
              s.v[i][j], vmax[j]);
        }
      }
    }
    arm = std::move(s);
    sim_dirty = true;
    X_WL_step = -1;
  }

  /// One control period of the base velocity controller, then the segment the base follows.
  void updateBaseSegment() {
    const BaseLimits& lim = robot.baseLimits();
    double c = std::cos(base_pose[2]), sn = std::sin(base_pose[2]);
    // Current body-frame velocity.
    double vbx = c * base_vel_W[0] + sn * base_vel_W[1];
    double vby = -sn * base_vel_W[0] + c * base_vel_W[1];
    double tx = cmd.vx, ty = cmd.vy,
           tw = std::clamp(cmd.wz, -lim.max_angular_speed_radps, lim.max_angular_speed_radps);
    double sp = std::hypot(tx, ty);
    if (sp > lim.max_linear_speed_mps) {
      tx *= lim.max_linear_speed_mps / sp;
      ty *= lim.max_linear_speed_mps / sp;
    }
    double dx = tx - vbx, dy = ty - vby, dn = std::hypot(dx, dy),
           dmax = lim.max_linear_accel_mps2 * h;
    if (dn > dmax) {
      dx *= dmax / dn;
      dy *= dmax / dn;
    }
    double dw = std::clamp(tw - base_vel_W[2], -lim.max_angular_accel_radps2 * h,
                           lim.max_angular_accel_radps2 * h);
    base_seg.t0 = now();
    for (int i = 0; i < 3; ++i) {
      base_seg.p0[i] = base_pose[i];
      base_seg.v0[i] = base_vel_W[i];
    }
    base_seg.a[0] = (c * dx - sn * dy) / h;
    base_seg.a[1] = (sn * dx + c * dy) / h;
    base_seg.a[2] = dw / h;
  }

  void advanceBase(double t1) {
    double p[3], v[3];
    base_seg.eval(t1, p, v, nullptr);
    double dxw = p[0] - base_pose[0], dyw = p[1] - base_pose[1], dth = p[2] - base_pose[2];
    double c = std::cos(base_pose[2]), sn = std::sin(base_pose[2]);
    double dxb = c * dxw + sn * dyw, dyb = -sn * dxw + c * dyw;
    for (int i = 0; i < 3; ++i) {
      base_pose[i] = p[i];
      base_vel_W[i] = v[i];
    }
    // Odometry: the true body-frame increment with seeded random-walk noise.
    double ds = std::hypot(dxb, dyb);
    if (ds > 0.0 || dth != 0.0) {
      const OdometryNoise& nz = robot.odometryNoise();
      double sl = nz.linear_per_m * std::sqrt(ds);
      double sa = std::sqrt(nz.angular_per_rad * nz.angular_per_rad * std::abs(dth) +
                            nz.angular_per_m * nz.angular_per_m * ds);
      double ex = sl * normal(rng), ey = sl * normal(rng), eth = sa * normal(rng);
      double oc = std::cos(odom.yaw), os = std::sin(odom.yaw);
      odom.x += oc * (dxb + ex) - os * (dyb + ey);
      odom.y += os * (dxb + ex) + oc * (dyb + ey);
      odom.yaw = wrapAngle(odom.yaw + dth + eth);
    }
  }

  const std::vector<Eigen::Isometry3d>& linkPoses() {
    if (X_WL_step == n_steps) return X_WL;
    double q[16];
    arm.eval(now(), q, nullptr, nullptr);
    const auto& links = robot.links();
    X_WL[0] = planarPose(base_pose[0], base_pose[1], base_pose[2]);
    for (std::size_t k = 1; k < links.size(); ++k) {
      const RobotLink& l = links[k];
      Eigen::Isometry3d X = X_WL[link_parent[k]] * l.X_PJ;
      if (link_arm_joint[k] >= 0) X = X * Eigen::AngleAxisd(q[link_arm_joint[k]], l.axis);
      X_WL[k] = X;
    }
    X_WL_step = n_steps;
    return X_WL;
  }

  // =============================================================================== vacuum ===
  void tryAttach() {
    const Eigen::Isometry3d X_WE = linkPoses()[cup_link];
    const GripperSpec& g = robot.gripper();
    const Eigen::Vector3d axis = X_WE.linear().col(2), tip = X_WE.translation();
    const double cos_tilt = std::cos(g.max_tilt_deg * M_PI / 180.0);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      PartRuntime& p = parts[i];
      Eigen::AlignedBox3d box = p.collider.aabbInWorld(p.X_WO, g.contact_tolerance_m + 0.01);
      if (!box.contains(tip)) continue;
      for (const detail::ColliderShape& s : p.collider.shapes) {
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
              logger()->info("vacuum: {} ({:.2f} kg) exceeds the payload", p.spec.id,
                             p.cls->mass_kg);
              return;
            }
            attach(static_cast<int>(i), X_WE);
            return;
          }
        }
      }
    }
  }

  void attach(int i, const Eigen::Isometry3d& X_WE) {
    PartRuntime& p = parts[i];
    held = i;
    X_EO_held = X_WE.inverse() * p.X_WO;
    SimTK::Constraint::Weld& w = welds[p.weld];
    w.setDefaultFrameOnBody1(toSimTK(X_BodyLink[cup_link]));
    w.setDefaultFrameOnBody2(toSimTK(X_EO_held.inverse()));
    topology_dirty = true;
    p.asleep = false;
    p.rest_time_s = 0.0;
    sim_dirty = true;
    logger()->debug("vacuum: holding {}", p.spec.id);
  }

  void release() {
    if (held < 0) return;
    PartRuntime& p = parts[held];
    p.asleep = false;
    p.rest_time_s = 0.0;
    held = -1;
    sim_dirty = true;
    logger()->debug("vacuum: released {}", p.spec.id);
  }

  // ========================================================================== sleep / wake ===
  bool anyFreeAwake() const {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i].asleep && static_cast<int>(i) != held) return true;
    }
    return false;
  }

  void wakeCheck() {
    std::vector<Eigen::AlignedBox3d> movers;
    const auto& X = linkPoses();
    bool robot_moving =
        std::abs(base_vel_W[0]) + std::abs(base_vel_W[1]) + std::abs(base_vel_W[2]) > 0.0 ||
        now() < arm.endTime() + 0.05;
    if (robot_moving) {
      for (const auto& [link, col] : link_colliders)
        movers.push_back(col.aabbInWorld(X[link], 0.01));
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const PartRuntime& p = parts[i];
      if (p.asleep) continue;
      if (static_cast<int>(i) == held || p.v_WO.norm() > 2.5 * options.sleep_speed_mps ||
          p.w_W.norm() > 10.0 * options.sleep_speed_mps) {
        movers.push_back(p.collider.aabbInWorld(p.X_WO, 0.01));
      }
    }
    for (PartRuntime& p : parts) {
      if (!p.asleep) continue;
      Eigen::AlignedBox3d box = p.collider.aabbInWorld(p.X_WO, 0.0);
      for (const auto& m : movers) {
        if (box.intersects(m)) {
          p.asleep = false;
          p.rest_time_s = 0.0;
          sim_dirty = true;
          break;
        }
      }
    }
  }

  void wakeAround(const Eigen::AlignedBox3d& region) {
    for (PartRuntime& p : parts) {
      if (p.asleep && p.collider.aabbInWorld(p.X_WO, 0.0).intersects(region)) {
        p.asleep = false;
        p.rest_time_s = 0.0;
        sim_dirty = true;
      }
    }
  }

  // ================================================================================= step ===
  void substep() {
    const double t1 = static_cast<double>(n_steps + 1) * h;
    updateBaseSegment();
    bool integrate = anyFreeAwake();
    if (integrate) {
      if (!sim_active || sim_dirty) syncSimbody();
      // Fast parts (a plate falling into a bin) take micro-steps of at most 1 mm so they cannot
      // jump through a 3 mm plate lying below.
      double vmax = 0.0;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        if (!parts[i].asleep && static_cast<int>(i) != held)
          vmax = std::max(vmax, parts[i].v_WO.norm() + 0.3 * parts[i].w_W.norm());
      }
      micro_steps = std::clamp(static_cast<int>(std::ceil(vmax * h / 0.0005)), 1, 8);
      const double t0 = static_cast<double>(n_steps) * h;
      bool failed = false;
      try {
        for (int k = 1; k < micro_steps; ++k) integ->stepTo(t0 + h * k / micro_steps);
        integ->stepTo(t1);
      } catch (const std::exception& e) {
        // A prescribed robot driven through parts can squeeze them without bound; rather than
        // abort the run, freeze the awake parts where they were and carry on.
        logger()->warn("sim: integration failed at t={:.3f} s ({}); awake parts frozen", now(),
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
        sim_dirty = true;
        sim_active = false;
      }
      const SimTK::State& s = integ->getState();
      for (std::size_t i = 0; i < parts.size() && !failed; ++i) {
        PartRuntime& p = parts[i];
        if (p.asleep) continue;
        const SimTK::MobilizedBody& m = matter.getMobilizedBody(p.mobod);
        Eigen::Isometry3d X = fromSimTK(m.getBodyTransform(s));
        const SimTK::SpatialVec& V = m.getBodyVelocity(s);
        if (!X.matrix().allFinite() || !std::isfinite(V[0].norm() + V[1].norm())) {
          p.asleep = true;  // keep the last good pose
          p.v_WO.setZero();
          p.w_W.setZero();
          sim_dirty = true;
          continue;
        }
        p.X_WO = X;
        p.w_W = fromVec3(V[0]);
        p.v_WO = fromVec3(V[1]);
        p.pose_version++;
      }
    } else {
      sim_active = false;
    }
    advanceBase(t1);
    n_steps++;
    substeps++;
    if (held >= 0 && !integrate) {  // kinematic while nothing else moves: the weld is exact
      PartRuntime& p = parts[held];
      Eigen::Isometry3d X_new = linkPoses()[cup_link] * X_EO_held;
      p.v_WO = (X_new.translation() - p.X_WO.translation()) / h;
      Eigen::AngleAxisd dR(X_new.linear() * p.X_WO.linear().transpose());
      p.w_W = dR.axis() * dR.angle() / h;
      p.X_WO = X_new;
      p.pose_version++;
    }
    if (vacuum && held < 0) tryAttach();
    if (integrate || n_steps % 10 == 0) wakeCheck();
    if (integrate && options.allow_sleep) {
      for (std::size_t i = 0; i < parts.size(); ++i) {
        PartRuntime& p = parts[i];
        if (p.asleep || static_cast<int>(i) == held) continue;
        Eigen::Vector3d v_com = p.v_WO + p.w_W.cross(p.X_WO.linear() * p.cls->com_O_m);
        bool slow =
            v_com.norm() < options.sleep_speed_mps && p.w_W.norm() < 10.0 * options.sleep_speed_mps;
        p.rest_time_s = slow ? p.rest_time_s + h : 0.0;
      }
      // A resting part sleeps only with every awake part it touches (a stack sleeps as one island;
      // putting half a stack to sleep would jolt the other half awake again).
      std::vector<int> ready;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const PartRuntime& p = parts[i];
        if (p.asleep || static_cast<int>(i) == held) continue;
        bool lost = p.X_WO.translation().z() < -1.0;  // fell out of the world
        if (p.rest_time_s < options.sleep_after_s && !lost) continue;
        bool blocked = false;
        Eigen::AlignedBox3d box = p.collider.aabbInWorld(p.X_WO, 0.01);
        for (std::size_t j = 0; j < parts.size() && !blocked && !lost; ++j) {
          const PartRuntime& q = parts[j];
          if (j == i || q.asleep) continue;
          bool q_resting = static_cast<int>(j) != held && q.rest_time_s >= options.sleep_after_s;
          if (!q_resting && box.intersects(q.collider.aabbInWorld(q.X_WO, 0.01))) blocked = true;
        }
        if (!blocked) ready.push_back(static_cast<int>(i));
      }
      for (int i : ready) {
        PartRuntime& p = parts[i];
        p.asleep = true;
        p.v_WO.setZero();
        p.w_W.setZero();
        sim_dirty = true;
      }
    }
    // Obstacles with a lifetime.
    for (std::size_t i = 0; i < obstacles.size();) {
      const ObstacleState& o = obstacles[i].state;
      if (o.spec.lifetime_s > 0.0 && now() >= o.spawn_time_s + o.spec.lifetime_s) {
        removeObstacle(o.id);
      } else {
        ++i;
      }
    }
  }

  void step(double dt) {
    if (!(dt > 0.0)) throw std::invalid_argument("World::step: dt must be positive");
    target_time += dt;
    while (static_cast<double>(n_steps + 1) * h <= target_time + 1e-9) substep();
  }

  // ============================================================================ obstacles ===
  int spawnObstacle(const ObstacleSpec& spec) {
    ObstacleRuntime o;
    o.state.id = next_obstacle_id++;
    o.state.name = "obstacle_" + std::to_string(o.state.id);
    o.state.spec = spec;
    o.state.spawn_time_s = now();
    o.collider = detail::Collider::fromShapes(obstacleShapes(spec.shape), kSampleSpacing);
    o.X_WB = planarPose(spec.pose.x, spec.pose.y, spec.pose.yaw);
    o.aabb = o.collider.aabbInWorld(o.X_WB, 0.0);
    wakeAround(o.aabb);
    SceneBody b;
    b.id = next_scene_id++;
    b.name = o.state.name;
    b.kind = BodyKind::kObstacle;
    b.shapes = obstacleShapes(spec.shape);
    b.X_WB = o.X_WB;
    b.pose_version = 1;
    scene.bodies.push_back(b);
    scene.structure_version++;
    obstacles.push_back(std::move(o));
    return obstacles.back().state.id;
  }

  ObstacleRuntime* findObstacle(int id) {
    for (auto& o : obstacles) {
      if (o.state.id == id) return &o;
    }
    return nullptr;
  }

  SceneBody* sceneBody(const std::string& name) {
    for (auto& b : scene.bodies) {
      if (b.name == name) return &b;
    }
    return nullptr;
  }

  void moveObstacle(int id, const Pose2& pose) {
    ObstacleRuntime* o = findObstacle(id);
    if (!o) throw std::out_of_range("World::moveObstacle: no obstacle " + std::to_string(id));
    o->state.spec.pose = pose;
    o->X_WB = planarPose(pose.x, pose.y, pose.yaw);
    o->aabb = o->collider.aabbInWorld(o->X_WB, 0.0);
    wakeAround(o->aabb);
    if (SceneBody* b = sceneBody(o->state.name)) {
      b->X_WB = o->X_WB;
      b->pose_version++;
    }
  }

  void removeObstacle(int id) {
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      if (obstacles[i].state.id != id) continue;
      wakeAround(obstacles[i].aabb);
      std::string name = obstacles[i].state.name;
      obstacles.erase(obstacles.begin() + static_cast<long>(i));
      scene.bodies.erase(std::remove_if(scene.bodies.begin(), scene.bodies.end(),
                                        [&](const SceneBody& b) { return b.name == name; }),
                         scene.bodies.end());
      for (PartRuntime& p : parts) {  // indices after the erased body moved down
        p.scene_index = -1;
      }
      for (std::size_t k = 0; k < scene.bodies.size(); ++k) {
        if (scene.bodies[k].kind != BodyKind::kPart) continue;
        for (PartRuntime& p : parts) {
          if (p.spec.id == scene.bodies[k].name) p.scene_index = static_cast<int>(k);
        }
      }
      scene.structure_version++;
      return;
    }
  }

  // ============================================================================= queries ===
  PartState partState(std::size_t i) const {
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

  const SceneGeometry& sceneGeometry() {
    const auto& X = linkPoses();
    for (std::size_t r = 0; r < robot_scene_link.size(); ++r) {
      SceneBody& b = scene.bodies[n_static_scene + r];
      const Eigen::Isometry3d& Xl = X[robot_scene_link[r]];
      if (b.pose_version == 0 || !(b.X_WB.matrix() == Xl.matrix())) {
        b.X_WB = Xl;
        b.pose_version++;
      }
    }
    for (PartRuntime& p : parts) {
      SceneBody& b = scene.bodies[p.scene_index];
      if (!(b.X_WB.matrix() == p.X_WO.matrix())) {
        b.X_WB = p.X_WO;
        b.pose_version++;
      }
    }
    scene.time_s = now();
    return scene;
  }
};

// ================================================================================ World API ===
World::World(const Scenario& scenario, const RobotModel& robot, const PartCatalog& catalog,
             std::uint64_t seed, const WorldOptions& options)
    : impl_(std::make_unique<Impl>(scenario, robot, catalog, seed, options)) {}

std::unique_ptr<World> World::load(const std::string& scenario_name_or_path,
                                   const std::string& source_root, std::uint64_t seed,
                                   const WorldOptions& options) {
  Scenario s = loadScenario(scenarioPath(scenario_name_or_path, source_root));
  RobotModel r = RobotModel::load(s.robot_file);
  PartCatalog c = PartCatalog::load(s.catalog_file);
  return std::make_unique<World>(s, r, c, seed, options);
}

World::~World() = default;

void World::step(double dt_s) { impl_->step(dt_s); }
double World::time() const { return impl_->now(); }

void World::setBaseVelocity(double vx, double vy, double wz) {
  impl_->cmd = BaseVelocity{vx, vy, wz};
}
BaseVelocity World::baseVelocityCommand() const { return impl_->cmd; }
BaseVelocity World::baseVelocity() const {
  const double* v = impl_->base_vel_W;
  double c = std::cos(impl_->base_pose[2]), s = std::sin(impl_->base_pose[2]);
  return BaseVelocity{c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]};
}
Pose2 World::trueBasePose() const {
  return Pose2{impl_->base_pose[0], impl_->base_pose[1], wrapAngle(impl_->base_pose[2])};
}
Pose2 World::odometry() const { return impl_->odom; }
void World::setBasePose(const Pose2& pose) { impl_->setBasePose(pose); }

void World::setArmTrajectory(const JointTrajectory& trajectory) {
  impl_->setArmTrajectory(trajectory);
}
void World::setArmPositions(const std::vector<double>& q_rad) { impl_->setArmPositions(q_rad); }
std::vector<double> World::armJointPositions() const { return impl_->armAt(impl_->now(), 0); }
std::vector<double> World::armJointVelocities() const { return impl_->armAt(impl_->now(), 1); }
bool World::armTrajectoryDone() const { return impl_->now() >= impl_->arm.endTime() - 1e-12; }
Eigen::Isometry3d World::framePose(const std::string& frame) const {
  int i = impl_->robot.linkIndex(frame);
  if (i < 0) throw std::out_of_range("World::framePose: no robot frame " + frame);
  return impl_->linkPoses()[i];
}

void World::setVacuum(bool on) {
  impl_->vacuum = on;
  if (!on) impl_->release();
}
bool World::vacuumOn() const { return impl_->vacuum; }
bool World::isHolding() const { return impl_->held >= 0; }
std::optional<std::string> World::heldPartId() const {
  if (impl_->held < 0) return std::nullopt;
  return impl_->parts[impl_->held].spec.id;
}

std::vector<PartState> World::partStates() const {
  std::vector<PartState> out;
  for (std::size_t i = 0; i < impl_->parts.size(); ++i) out.push_back(impl_->partState(i));
  return out;
}
std::optional<PartState> World::partState(const std::string& id) const {
  for (std::size_t i = 0; i < impl_->parts.size(); ++i) {
    if (impl_->parts[i].spec.id == id) return impl_->partState(i);
  }
  return std::nullopt;
}
void World::setPartPose(const std::string& id, const Eigen::Isometry3d& X_WO) {
  for (std::size_t i = 0; i < impl_->parts.size(); ++i) {
    auto& p = impl_->parts[i];
    if (p.spec.id != id) continue;
    if (static_cast<int>(i) == impl_->held) impl_->release();
    p.X_WO = X_WO;
    p.v_WO.setZero();
    p.w_W.setZero();
    p.asleep = false;
    p.rest_time_s = 0.0;
    p.pose_version++;
    impl_->sim_dirty = true;
    return;
  }
  throw std::out_of_range("World::setPartPose: no part " + id);
}

int World::spawnObstacle(const ObstacleSpec& spec) { return impl_->spawnObstacle(spec); }
void World::moveObstacle(int id, const Pose2& pose) { impl_->moveObstacle(id, pose); }
void World::removeObstacle(int id) { impl_->removeObstacle(id); }
std::vector<ObstacleState> World::obstacles() const {
  std::vector<ObstacleState> out;
  for (const auto& o : impl_->obstacles) out.push_back(o.state);
  return out;
}

const SceneGeometry& World::sceneGeometry() { return impl_->sceneGeometry(); }

WorldSnapshot World::snapshot() const {
  WorldSnapshot s;
  s.time_s = time();
  s.base_pose_true = trueBasePose();
  s.base_odometry = odometry();
  s.base_velocity = baseVelocity();
  s.base_velocity_cmd = impl_->cmd;
  s.arm_q_rad = armJointPositions();
  s.arm_qd_radps = armJointVelocities();
  s.arm_trajectory_done = armTrajectoryDone();
  s.X_WE = impl_->linkPoses()[impl_->cup_link];
  s.vacuum_on = impl_->vacuum;
  s.holding = isHolding();
  s.held_part_id = heldPartId().value_or("");
  s.parts = partStates();
  s.obstacles = obstacles();
  return s;
}

const Scenario& World::scenario() const { return impl_->scenario; }
const RobotModel& World::robot() const { return impl_->robot; }
const PartCatalog& World::catalog() const { return impl_->catalog; }
std::uint64_t World::seed() const { return impl_->seed; }
std::uint64_t World::substepCount() const { return impl_->substeps; }
int World::awakePartCount() const {
  int n = 0;
  for (const auto& p : impl_->parts) n += p.asleep ? 0 : 1;
  return n;
}

}  // namespace evb::sim
