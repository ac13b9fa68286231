// The robot I/O seam over the simulator: the World's odometry, encoders, vacuum sensor and
// actuators, and the Embree sensors for the lasers and the camera.
#pragma once

#include <cstdint>
#include <vector>

#include "server/mission/robot_io.h"

namespace evb::sim {
class World;
class Sensors;
}  // namespace evb::sim

namespace evb::mission {

/// RobotIo on a simulated World and its Sensors (both must outlive it). The label image of the
/// last camera frame (which body each pixel shows) is kept for the simulated operator, who sees
/// the scene as a person does; the robot never reads it.
class SimRobotIo final : public RobotIo {
 public:
  SimRobotIo(sim::World& world, sim::Sensors& sensors);

  double time() const override;
  sim::Pose2 odometry() const override;
  std::vector<sim::LaserScan> scanLasers() override;
  void captureRgbd(sim::RgbdFrame& frame) override;
  const sim::CameraIntrinsics& cameraIntrinsics() const override;
  sim::ArmConfig armJointPositions() const override;
  bool armTrajectoryDone() const override;
  bool vacuumHolding() const override;
  const sim::SceneGeometry& workspaceGeometry() override;
  std::optional<std::string> heldPartName() const override;
  void commandBase(const sim::BaseTwist& twist) override;
  void commandArm(const sim::JointTrajectory& trajectory) override;
  void holdArm() override;
  void commandVacuum(bool on) override;

  /// Body id per pixel of the last frame captured (-1: no body). Rendering it costs nothing in
  /// noise or determinism.
  const std::vector<std::int32_t>& lastFrameLabels() const { return labels_; }

 private:
  sim::World& world_;
  sim::Sensors& sensors_;
  std::vector<std::int32_t> labels_;
};

}  // namespace evb::mission
