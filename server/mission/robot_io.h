// The robot I/O seam: what the mission's robot reads from its hardware and what it commands.
// The simulator implements it (SimRobotIo); a real KMR iiwa driver would plug in here.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::mission {

/// Sensors and actuators of the KMR iiwa as the robot's own software sees them. Readings are what
/// the robot's sensors say (odometry drifts, scans and images are noisy); nothing here is ground
/// truth except where a comment says what a real robot would use instead. One thread calls it.
class RobotIo {
 public:
  virtual ~RobotIo() = default;

  /// The robot's clock (s).
  virtual double time() const = 0;

  // --- readings
  /// Dead-reckoned base pose from the wheel encoders.
  virtual sim::Pose2 odometry() const = 0;
  /// One sweep of every laser scanner now.
  virtual std::vector<sim::LaserScan> scanLasers() = 0;
  /// One RGB-D frame of the eye-in-hand camera now (frame_number is left to the caller).
  virtual void captureRgbd(sim::RgbdFrame& frame) = 0;
  virtual const sim::CameraIntrinsics& cameraIntrinsics() const = 0;
  /// Arm joint encoders (rad), iiwa_joint_1 first.
  virtual sim::ArmConfig armJointPositions() const = 0;
  /// The arm's controller has finished the last commanded trajectory.
  virtual bool armTrajectoryDone() const = 0;
  /// The vacuum sensor: a part is held on the cup.
  virtual bool vacuumHolding() const = 0;

  // --- the cell model the arm planners check against. A real robot has its surveyed cell model
  // (table, tray, bins, neighbours) and the parts it has detected; the simulator hands over its
  // scene geometry, and the name of the body on the cup, which a real robot knows from the
  // detection it grasped.
  virtual const sim::SceneGeometry& workspaceGeometry() = 0;
  virtual std::optional<std::string> heldPartName() const = 0;

  // --- commands
  /// Body-frame velocity of the base, held until the next command; the drive ramps within limits.
  virtual void commandBase(const sim::BaseTwist& twist) = 0;
  /// Replaces the arm's motion by this trajectory, starting now.
  virtual void commandArm(const sim::JointTrajectory& trajectory) = 0;
  /// Stops the arm where it is now.
  virtual void holdArm() = 0;
  virtual void commandVacuum(bool on) = 0;
};

}  // namespace evb::mission
