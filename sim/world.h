// The simulated workstation: a Simbody model of the static scene, the KMR iiwa (from its URDF), the
// parts, the bins and the case-B obstacles, advanced deterministically by step(). Pimpl: no Simbody
// here.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/part_catalog.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"
#include "sim/types.h"

namespace evb::sim {

/// A dynamic obstacle (case B): a kinematic box or cylinder standing on the floor.
struct ObstacleSpec {
  ObstacleShapeSpec shape;
  Pose2 pose;               // centre of its footprint
  double lifetime_s = 0.0;  // removed automatically after this long; <= 0: stays until removed
};

/// Where a part is now, as ground truth.
struct PartState {
  std::string id;
  PartClass part_class = PartClass::kCoverPlateA;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_WO_mps = Eigen::Vector3d::Zero();  // linear velocity of O's origin
  bool asleep = false;  // locked at rest (woken by contact with a moving body or by a grasp)
  bool held = false;
};

/// A live obstacle.
struct ObstacleState {
  int id = -1;
  std::string name;  // "obstacle_1"
  ObstacleSpec spec;
  double spawn_time_s = 0.0;
};

/// Everything observable at one instant (ground truth and the robot's own sensors' readings).
struct WorldSnapshot {
  double time_s = 0.0;
  Pose2 base_pose_true;
  Pose2 base_odometry;          // drifting dead-reckoning estimate
  BaseTwist base_velocity;      // true body-frame velocity
  BaseTwist base_velocity_cmd;  // last command
  std::vector<double> arm_q_rad;
  std::vector<double> arm_qd_radps;
  bool arm_trajectory_done = true;
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();  // suction cup tool frame
  bool vacuum_on = false;
  bool holding = false;
  std::string held_part_id;  // "" when not holding
  std::vector<PartState> parts;
  std::vector<ObstacleState> obstacles;
};

/// Tuning of the simulation (defaults are what the tests and benchmarks use).
struct WorldOptions {
  double max_substep_s = 0.001;   // control and integration substep (parts awake: micro-steps)
  bool allow_sleep = true;        // lock parts at rest
  double sleep_speed_mps = 0.02;  // a part slower than this (spin < 10x this in rad/s) ...
  double sleep_after_s = 0.3;     // ... for this long goes to sleep
  double sleep_average_s = 0.05;  // speeds are judged averaged over about this long
};

/// The simulated workstation. Guarantees: step() is deterministic (same scenario, robot, seed and
/// command sequence give bit-identical states); the base obeys its speed and acceleration limits;
/// the arm follows the commanded trajectory exactly (prescribed motion) within its position limits;
/// a part is held only under the vacuum rules of GripperSpec. Not thread-safe: one thread owns a
/// World.
class World {
 public:
  /// Throws std::invalid_argument, naming the field, for WorldOptions out of range.
  World(const Scenario& scenario, const RobotModel& robot, const PartCatalog& catalog,
        std::uint64_t seed, const WorldOptions& options = {});
  /// Loads the scenario (name or path), its robot and catalogue, and builds the world.
  static std::unique_ptr<World> load(const std::string& scenario_name_or_path,
                                     const std::string& source_root, std::uint64_t seed,
                                     const WorldOptions& options = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Advances the simulation by dt_s (> 0) seconds of sim time.
  void step(double dt_s);
  double time() const;

  // --- base
  // ---------------------------------------------------------------------------------------
  /// Commands a body-frame velocity; the controller ramps to it within the acceleration limits and
  /// clamps it to the speed limits. Held until the next command.
  void setBaseVelocity(const BaseTwist& command);
  BaseTwist baseVelocityCommand() const;
  BaseTwist baseVelocity() const;  // true body-frame velocity
  Pose2 trueBasePose() const;
  /// Dead-reckoned pose with seeded drift (starts at the true start pose).
  Pose2 odometry() const;
  /// Teleports the base (and resets its velocity and the odometry to the pose); for tests and
  /// setup.
  void setBasePose(const Pose2& pose);

  // --- arm
  // ----------------------------------------------------------------------------------------
  /// Replaces the arm's motion by this trajectory, starting now. Throws std::invalid_argument if
  /// the sizes are wrong or times are not increasing; positions are clamped to the joint limits.
  void setArmTrajectory(const JointTrajectory& trajectory);
  /// Puts the arm at q at once (no motion); for setup and tests.
  void setArmPositions(const std::vector<double>& q_rad);
  std::vector<double> armJointPositions() const;
  std::vector<double> armJointVelocities() const;
  bool armTrajectoryDone() const;
  /// True pose in W of any URDF link/frame ("suction_cup", "camera_optical_frame", "laser_front").
  Eigen::Isometry3d framePose(const std::string& frame) const;

  // --- vacuum gripper
  // -----------------------------------------------------------------------------
  /// Vacuum on: the next part whose flat face the cup touches (tilt, payload rules) is welded to
  /// it, checked on every substep while on and not holding. Vacuum off: the part is released.
  void setVacuum(bool on);
  bool vacuumOn() const;
  bool isHolding() const;
  std::optional<std::string> heldPartId() const;

  // --- parts
  // --------------------------------------------------------------------------------------
  std::vector<PartState> partStates() const;
  std::optional<PartState> partState(const std::string& id) const;
  /// Puts a part at X_WO with zero velocity, awake (tests: drops above a bin, on the floor, ...).
  void setPartPose(const std::string& id, const Eigen::Isometry3d& X_WO);

  // --- obstacles
  // ----------------------------------------------------------------------------------
  /// Adds an obstacle; returns its id (stable, never reused). Bumps the scene's structure_version.
  int spawnObstacle(const ObstacleSpec& spec);
  void moveObstacle(int id, const Pose2& pose);  // throws std::out_of_range for an unknown id
  void removeObstacle(int id);                   // no-op for an unknown id
  std::vector<ObstacleState> obstacles() const;

  // --- geometry and snapshots
  // ---------------------------------------------------------------------
  /// Every body (static, robot links with visuals, parts, obstacles) with current poses; a body's
  /// pose_version changes only when it moved since the previous call. The reference stays valid
  /// until the next non-const call.
  const SceneGeometry& sceneGeometry();
  WorldSnapshot snapshot() const;

  const Scenario& scenario() const;
  const RobotModel& robot() const;
  const PartCatalog& catalog() const;
  std::uint64_t seed() const;

  /// Counters for benchmarks: integrator substeps taken, parts awake now.
  std::uint64_t substepCount() const;
  int awakePartCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::sim
