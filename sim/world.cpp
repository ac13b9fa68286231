// The Simbody world: World::Impl composes the pieces in sim/detail/ and runs the substep loop.
// Design (why it looks like this):
// - The robot is prescribed motion on a Simbody tree built from the URDF (detail/
//   world_model_builder): the base follows the segment of a velocity controller that ramps to the
//   commanded twist within the limits, 1 ms control period (detail/base_drive); the arm follows a
//   cubic Hermite spline (detail/arm_motion).
// - Parts are Free mobilizers with the catalogue's mass and inertia; contact is a Force::Custom on
//   sampled edge points (detail/contact_force, detail/contact_model).
// - Fixed-step semi-explicit Euler (1 ms) keeps stepping bit-for-bit deterministic (detail/
//   part_dynamics). Parts at rest are locked (detail/part_sleep); when no free part is awake the
//   integrator is bypassed and only the robot kinematics advance (detail/robot_links), so an idle
//   world costs microseconds per control tick.
// - The vacuum hold is a Constraint::Weld per part, disabled by default, whose frames are set to
//   the cup/part relative pose at attachment (detail/vacuum_gripper).
// - Obstacles (detail/obstacle_set) and the published SceneGeometry (detail/scene_publisher) are
//   bookkeeping around the same bodies.
// No Simbody here: this file only forwards to the pieces, in the order the substep needs them.
#include "sim/world.h"

#include <cmath>
#include <stdexcept>

#include "sim/detail/arm_motion.h"
#include "sim/detail/base_drive.h"
#include "sim/detail/contact_force.h"
#include "sim/detail/obstacle_set.h"
#include "sim/detail/part_dynamics.h"
#include "sim/detail/part_sleep.h"
#include "sim/detail/robot_links.h"
#include "sim/detail/scene_publisher.h"
#include "sim/detail/vacuum_gripper.h"
#include "sim/detail/world_bodies.h"
#include "sim/detail/world_model_builder.h"

namespace evb::sim {

struct World::Impl {
  Scenario scenario;
  RobotModel robot;
  PartCatalog catalog;
  WorldOptions options;
  std::uint64_t seed;

  // --- time -----------------------------------------------------------------------------------
  double h = 0.001;
  std::int64_t n_steps = 0;
  double target_time = 0.0;
  std::uint64_t substeps = 0;
  double now() const { return static_cast<double>(n_steps) * h; }

  // --- the pieces -----------------------------------------------------------------------------
  // The Simbody model's callbacks keep pointers to base, arm, links, part_set, statics and
  // obstacles (Impl is never moved); dynamics, which owns the model, is destroyed first.
  detail::BaseDrive base;
  detail::ArmMotion arm;
  detail::RobotLinks links;
  detail::PartSet part_set;
  std::vector<detail::StaticCollider> statics;
  detail::ObstacleSet obstacles;
  detail::VacuumGripper gripper;
  detail::PartSleep sleep;
  detail::ScenePublisher scene;
  detail::PartDynamics dynamics;

  Impl(const Scenario& s, const RobotModel& r, const PartCatalog& c, std::uint64_t sd,
       const WorldOptions& o)
      : scenario(s),
        robot(r),
        catalog(c),
        options(o),
        seed(sd),
        base(robot.baseLimits(), robot.odometryNoise(), sd),
        arm(robot),
        gripper(robot.gripper()),
        sleep(options) {
    h = options.max_substep_s;
    if (!(h > 0.0 && h <= 0.01))
      throw std::invalid_argument("WorldOptions::max_substep_s out of range");
    if (!(options.sleep_average_s > 0.0 && std::isfinite(options.sleep_average_s)))
      throw std::invalid_argument("WorldOptions::sleep_average_s must be positive");
    // The members, not the arguments: the model and the parts keep pointers into them.
    detail::buildRobot(robot, base, arm, dynamics.model(), links);
    statics = detail::buildStatics(scenario);
    part_set.parts = detail::buildParts(scenario, catalog, links, dynamics.model());
    detail::ContactSources contact{&part_set, &statics, &obstacles.items(), &links, h};
    detail::finishModel(dynamics.model(), contact, h);
    setBasePose(scenario.start_pose);
    setArmPositions(robot.armHome());
    scene.build(scenario, robot, part_set.parts);
  }

  // --- robot ----------------------------------------------------------------------------------
  void setBasePose(const Pose2& p) {
    base.setPose(p, now());
    part_set.sim_dirty = true;
    links.invalidate();
  }

  void setArmPositions(const std::vector<double>& q) {
    arm.setPositions(q, now());
    part_set.sim_dirty = true;
    links.invalidate();
  }

  void setArmTrajectory(const JointTrajectory& tr) {
    arm.setTrajectory(tr, now());
    part_set.sim_dirty = true;
    links.invalidate();
  }

  const std::vector<Eigen::Isometry3d>& linkPoses() {
    return links.poses(robot, base.pose(), arm, n_steps, now());
  }
  const Eigen::Isometry3d& cupPose() { return linkPoses()[links.cup_link]; }

  // --- step -----------------------------------------------------------------------------------
  void substep() {
    const double t1 = static_cast<double>(n_steps + 1) * h;
    base.updateSegment(now(), h);
    bool integrate = part_set.anyFreeAwake();
    if (integrate) {
      dynamics.integrate(part_set, now(), t1, h);
    } else {
      dynamics.idle();
    }
    base.advance(t1);
    n_steps++;
    substeps++;
    // Kinematic while nothing else moves: the weld is exact.
    if (part_set.held >= 0 && !integrate) gripper.carry(part_set, cupPose(), h);
    if (gripper.on() && part_set.held < 0) {
      gripper.tryAttach(cupPose(), links.X_BodyLink[links.cup_link], part_set, dynamics);
    }
    if (integrate || n_steps % 10 == 0) {
      const auto& X = linkPoses();
      bool robot_moving = base.moving() || now() < arm.endTime() + 0.05;
      sleep.wakeNearMovers(part_set, links.link_colliders, X, robot_moving);
    }
    if (integrate && options.allow_sleep) sleep.sleepAtRest(part_set, h);
    // Obstacles with a lifetime.
    for (int id : obstacles.expired(now())) removeObstacle(id);
  }

  void step(double dt) {
    if (!(dt > 0.0)) throw std::invalid_argument("World::step: dt must be positive");
    target_time += dt;
    while (static_cast<double>(n_steps + 1) * h <= target_time + 1e-9) substep();
  }

  // --- parts and the vacuum -------------------------------------------------------------------
  void setVacuum(bool on) {
    gripper.setOn(on);
    if (!on) gripper.release(part_set);
  }

  void setPartPose(const std::string& id, const Eigen::Isometry3d& X_WO) {
    for (std::size_t i = 0; i < part_set.parts.size(); ++i) {
      auto& p = part_set.parts[i];
      if (p.spec.id != id) continue;
      if (static_cast<int>(i) == part_set.held) gripper.release(part_set);
      p.X_WO = X_WO;
      p.v_WO.setZero();
      p.w_W.setZero();
      part_set.wake(p);
      p.pose_version++;
      return;
    }
    throw std::out_of_range("World::setPartPose: no part " + id);
  }

  // --- obstacles: the set's bookkeeping, the parts around them woken, the scene updated --------
  int spawnObstacle(const ObstacleSpec& spec) {
    const detail::ObstacleRuntime& o = obstacles.spawn(spec, now());
    detail::wakeAround(part_set, o.aabb);
    scene.addObstacle(o.state.name, detail::obstacleShapes(spec.shape), o.X_WB);
    return o.state.id;
  }

  void moveObstacle(int id, const Pose2& pose) {
    const detail::ObstacleRuntime& o = obstacles.move(id, pose);
    detail::wakeAround(part_set, o.aabb);
    scene.moveBody(o.state.name, o.X_WB);
  }

  void removeObstacle(int id) {
    const detail::ObstacleRuntime* o = obstacles.find(id);
    if (!o) return;
    detail::wakeAround(part_set, o->aabb);
    std::string name = o->state.name;
    obstacles.erase(id);
    scene.removeBody(name, part_set.parts);
  }

  const SceneGeometry& sceneGeometry() { return scene.publish(linkPoses(), part_set.parts, now()); }
};

// ================================================================================ World API ===
World::World(const Scenario& scenario, const RobotModel& robot, const PartCatalog& catalog,
             std::uint64_t seed, const WorldOptions& options)
    : impl_(std::make_unique<Impl>(scenario, robot, catalog, seed, options)) {}

std::unique_ptr<World> World::load(const std::string& scenario_name_or_path,
                                   const std::string& source_root, std::uint64_t seed,
                                   const WorldOptions& options) {
  Scenario s = loadScenario(scenarioPath(scenario_name_or_path, source_root),
                            source_root.empty() ? "" : source_root + "/assets");
  RobotModel r = RobotModel::load(s.robot_file);
  PartCatalog c = PartCatalog::load(s.catalog_file);
  return std::make_unique<World>(s, r, c, seed, options);
}

World::~World() = default;

void World::step(double dt_s) { impl_->step(dt_s); }
double World::time() const { return impl_->now(); }

void World::setBaseVelocity(const BaseTwist& command) { impl_->base.setCommand(command); }
BaseTwist World::baseVelocityCommand() const { return impl_->base.command(); }
BaseTwist World::baseVelocity() const { return impl_->base.bodyVelocity(); }
Pose2 World::trueBasePose() const { return impl_->base.truePose(); }
Pose2 World::odometry() const { return impl_->base.odometry(); }
void World::setBasePose(const Pose2& pose) { impl_->setBasePose(pose); }

void World::setArmTrajectory(const JointTrajectory& trajectory) {
  impl_->setArmTrajectory(trajectory);
}
void World::setArmPositions(const std::vector<double>& q_rad) { impl_->setArmPositions(q_rad); }
std::vector<double> World::armJointPositions() const { return impl_->arm.at(impl_->now(), 0); }
std::vector<double> World::armJointVelocities() const { return impl_->arm.at(impl_->now(), 1); }
bool World::armTrajectoryDone() const { return impl_->now() >= impl_->arm.endTime() - 1e-12; }
Eigen::Isometry3d World::framePose(const std::string& frame) const {
  int i = impl_->robot.linkIndex(frame);
  if (i < 0) throw std::out_of_range("World::framePose: no robot frame " + frame);
  return impl_->linkPoses()[i];
}

void World::setVacuum(bool on) { impl_->setVacuum(on); }
bool World::vacuumOn() const { return impl_->gripper.on(); }
bool World::isHolding() const { return impl_->part_set.held >= 0; }
std::optional<std::string> World::heldPartId() const {
  if (impl_->part_set.held < 0) return std::nullopt;
  return impl_->part_set.parts[impl_->part_set.held].spec.id;
}

std::vector<PartState> World::partStates() const {
  std::vector<PartState> out;
  for (std::size_t i = 0; i < impl_->part_set.parts.size(); ++i) {
    out.push_back(impl_->part_set.state(i));
  }
  return out;
}
std::optional<PartState> World::partState(const std::string& id) const {
  for (std::size_t i = 0; i < impl_->part_set.parts.size(); ++i) {
    if (impl_->part_set.parts[i].spec.id == id) return impl_->part_set.state(i);
  }
  return std::nullopt;
}
void World::setPartPose(const std::string& id, const Eigen::Isometry3d& X_WO) {
  impl_->setPartPose(id, X_WO);
}

int World::spawnObstacle(const ObstacleSpec& spec) { return impl_->spawnObstacle(spec); }
void World::moveObstacle(int id, const Pose2& pose) { impl_->moveObstacle(id, pose); }
void World::removeObstacle(int id) { impl_->removeObstacle(id); }
std::vector<ObstacleState> World::obstacles() const { return impl_->obstacles.states(); }

const SceneGeometry& World::sceneGeometry() { return impl_->sceneGeometry(); }

WorldSnapshot World::snapshot() const {
  WorldSnapshot s;
  s.time_s = time();
  s.base_pose_true = trueBasePose();
  s.base_odometry = odometry();
  s.base_velocity = baseVelocity();
  s.base_velocity_cmd = impl_->base.command();
  s.arm_q_rad = armJointPositions();
  s.arm_qd_radps = armJointVelocities();
  s.arm_trajectory_done = armTrajectoryDone();
  s.X_WE = impl_->cupPose();
  s.vacuum_on = impl_->gripper.on();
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
  for (const auto& p : impl_->part_set.parts) n += p.asleep ? 0 : 1;
  return n;
}

}  // namespace evb::sim
