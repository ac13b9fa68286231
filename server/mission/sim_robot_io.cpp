// The simulated robot's I/O: readings from the World and the Embree sensors, commands to the World.
#include "server/mission/sim_robot_io.h"

#include "planning/arm_types.h"
#include "sim/profile.h"
#include "sim/sensors.h"
#include "sim/world.h"

namespace evb::mission {

SimRobotIo::SimRobotIo(sim::World& world, sim::Sensors& sensors)
    : world_(world), sensors_(sensors) {}

double SimRobotIo::time() const { return world_.time(); }

sim::Pose2 SimRobotIo::odometry() const { return world_.odometry(); }

std::vector<sim::LaserScan> SimRobotIo::scanLasers() {
  const sim::ProfileScope timed(sim::ProfileSection::kLasers);
  sensors_.sync(world_.sceneGeometry());
  // The scanners ride on the base: the sensor model places them at the base's true pose.
  return sensors_.scanLasers(planning::toIsometry(world_.trueBasePose()), world_.time());
}

void SimRobotIo::captureRgbd(sim::RgbdFrame& frame) {
  const sim::ProfileScope timed(sim::ProfileSection::kCamera);
  const Eigen::Isometry3d X_WC = world_.framePose("camera_optical_frame");
  sensors_.sync(world_.sceneGeometry());
  labels_.clear();
  sensors_.renderRgbd(X_WC, world_.time(), frame, &labels_);
}

const sim::CameraIntrinsics& SimRobotIo::cameraIntrinsics() const {
  return sensors_.camera().options().intrinsics;
}

sim::ArmConfig SimRobotIo::armJointPositions() const {
  return sim::toArmConfig(world_.armJointPositions());
}

bool SimRobotIo::armTrajectoryDone() const { return world_.armTrajectoryDone(); }

bool SimRobotIo::vacuumHolding() const { return world_.isHolding(); }

const sim::SceneGeometry& SimRobotIo::workspaceGeometry() { return world_.sceneGeometry(); }

std::optional<std::string> SimRobotIo::heldPartName() const { return world_.heldPartId(); }

void SimRobotIo::commandBase(const sim::BaseTwist& twist) { world_.setBaseVelocity(twist); }

void SimRobotIo::commandArm(const sim::JointTrajectory& trajectory) {
  world_.setArmTrajectory(trajectory);
}

void SimRobotIo::holdArm() { world_.setArmPositions(world_.armJointPositions()); }

void SimRobotIo::commandVacuum(bool on) { world_.setVacuum(on); }

}  // namespace evb::mission
