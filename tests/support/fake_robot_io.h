// A scripted robot I/O for unit tests of the mission's pieces: no Simbody, no Embree.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/mission/robot_io.h"
#include "sim/types.h"

namespace evb::mission::testing {

/// A robot whose sensors say what the test sets and whose commands are only recorded.
///
/// - Clock: starts at 0 s and moves only by setTime() / advance().
/// - Arm: commandArm() records the trajectory and makes armTrajectoryDone() false until the test
///   calls finishArmTrajectory() (the fake clock does not finish it, whatever its duration), which
///   also moves the reported joint positions to the trajectory's last point. holdArm() counts the
///   holds and stops the motion (armTrajectoryDone() true again). Done is true at the start.
/// - Camera: captureRgbd() fills a flat grey (128) 640x480 image with a constant depth
///   (setDepth(), 1 m by default) and the fake clock's time; it leaves frame_number alone.
/// - Lasers: scanLasers() returns the scans set by setScans() and counts its calls.
class FakeRobotIo : public RobotIo {
 public:
  // --- clock
  double time() const override { return time_s_; }
  void setTime(double t_s) { time_s_ = t_s; }
  void advance(double dt_s) { time_s_ += dt_s; }

  // --- readings
  sim::Pose2 odometry() const override { return odometry_; }
  void setOdometry(const sim::Pose2& pose) { odometry_ = pose; }

  std::vector<sim::LaserScan> scanLasers() override {
    ++scan_calls_;
    return scans_;
  }
  void setScans(std::vector<sim::LaserScan> scans) { scans_ = std::move(scans); }
  int scanCalls() const { return scan_calls_; }

  void captureRgbd(sim::RgbdFrame& frame) override {
    ++capture_calls_;
    const auto pixels = static_cast<std::size_t>(intrinsics_.width) * intrinsics_.height;
    frame.time_s = time_s_;
    frame.intrinsics = intrinsics_;
    frame.rgb.assign(pixels * 3, 128);
    frame.depth_m.assign(pixels, depth_m_);
    frame.X_WC_true = Eigen::Isometry3d::Identity();
  }
  const sim::CameraIntrinsics& cameraIntrinsics() const override { return intrinsics_; }
  void setDepth(float depth_m) { depth_m_ = depth_m; }
  int captureCalls() const { return capture_calls_; }

  sim::ArmConfig armJointPositions() const override { return arm_q_; }
  void setArmPositions(const sim::ArmConfig& q) { arm_q_ = q; }
  bool armTrajectoryDone() const override { return arm_done_; }
  /// The arm reaches the end of the last commanded trajectory.
  void finishArmTrajectory() {
    arm_done_ = true;
    if (!trajectories_.empty() && !trajectories_.back().positions_rad.empty()) {
      arm_q_ = trajectories_.back().positions_rad.back();
    }
  }

  bool vacuumHolding() const override { return vacuum_holding_; }
  void setVacuumHolding(bool holding) { vacuum_holding_ = holding; }

  // --- the cell model: an empty scene, and the held part's name the test sets.
  const sim::SceneGeometry& workspaceGeometry() override { return scene_; }
  std::optional<std::string> heldPartName() const override { return held_part_name_; }
  void setHeldPartName(std::optional<std::string> name) { held_part_name_ = std::move(name); }

  // --- commands, recorded
  void commandBase(const sim::BaseTwist& twist) override {
    last_twist_ = twist;
    ++base_commands_;
  }
  void commandArm(const sim::JointTrajectory& trajectory) override {
    trajectories_.push_back(trajectory);
    arm_done_ = false;
  }
  void holdArm() override {
    ++holds_;
    arm_done_ = true;
  }
  void commandVacuum(bool on) override { vacuum_commands_.push_back(on); }

  const std::optional<sim::BaseTwist>& lastBaseTwist() const { return last_twist_; }
  int baseCommands() const { return base_commands_; }
  const std::vector<sim::JointTrajectory>& trajectories() const { return trajectories_; }
  const std::vector<bool>& vacuumCommands() const { return vacuum_commands_; }
  int holdCount() const { return holds_; }

 private:
  double time_s_ = 0.0;
  sim::Pose2 odometry_;
  std::vector<sim::LaserScan> scans_;
  int scan_calls_ = 0;
  sim::CameraIntrinsics intrinsics_;  // 640x480
  float depth_m_ = 1.0f;
  int capture_calls_ = 0;
  sim::ArmConfig arm_q_ = sim::ArmConfig::Zero();
  bool arm_done_ = true;
  bool vacuum_holding_ = false;
  sim::SceneGeometry scene_;
  std::optional<std::string> held_part_name_;
  std::optional<sim::BaseTwist> last_twist_;
  int base_commands_ = 0;
  std::vector<sim::JointTrajectory> trajectories_;
  std::vector<bool> vacuum_commands_;
  int holds_ = 0;
};

/// A two-point trajectory from q = 0 to q = `to` (all joints) over `duration_s`.
inline sim::JointTrajectory straightTrajectory(double to, double duration_s) {
  sim::JointTrajectory trajectory;
  trajectory.times_s = {0.0, duration_s};
  trajectory.positions_rad = {sim::ArmConfig::Zero(), sim::ArmConfig::Constant(to)};
  return trajectory;
}

}  // namespace evb::mission::testing
