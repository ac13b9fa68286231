// The robot as described by assets/robot/kmr_iiwa.urdf (read with urdfdom) and kmr_iiwa.json
// (the limits and sensor parameters a URDF cannot say). No Simbody types here.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/scenario_error.h"
#include "sim/types.h"

namespace evb::sim {

/// Odometry drift: standard deviation of the error per metre driven / per radian turned.
struct OdometryNoise {
  double linear_per_m = 0.01;
  double angular_per_rad = 0.01;
  double angular_per_m = 0.002;
};

/// The vacuum gripper's rules for holding a part.
struct GripperSpec {
  std::string tool_frame = "suction_cup";
  double payload_kg = 10.0;
  double max_tilt_deg = 10.0;
  double contact_tolerance_m = 0.005;
  double cup_radius_m = 0.02;
};

/// The eye-in-hand RGB-D camera.
struct CameraSpec {
  std::string frame = "camera_optical_frame";
  CameraIntrinsics intrinsics;
  double depth_noise_coeff = 0.001;  // sigma = coeff * z^2
  double rate_hz = 15.0;
};

/// One 2D laser scanner; X_BL is its mounting pose in base_link (from the URDF).
struct LaserSpec {
  std::string frame;
  int beams = 541;
  double fov_rad = 0.0;
  double rate_hz = 12.5;
  double range_min_m = 0.1;
  double range_max_m = 29.0;
  double range_noise_sigma_m = 0.01;
  Eigen::Isometry3d X_BL = Eigen::Isometry3d::Identity();
};

/// One URDF link with its parent joint. Revolute joints rotate about `axis` (in the joint frame,
/// which is the child link frame at q = 0); X_PJ is the joint origin in the parent link's frame.
struct RobotLink {
  std::string name;
  std::string parent;  // "" for the root (base_link)
  std::string joint;   // name of the joint from the parent; "" for the root
  enum class JointType { kFixed, kRevolute } joint_type = JointType::kFixed;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double lower_rad = 0.0, upper_rad = 0.0, max_velocity_radps = 0.0;
  double mass_kg = 0.0;  // 0 for frames without inertia
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_kgm2 = Eigen::Matrix3d::Zero();  // about the COM, link axes
  std::vector<Shape> visuals;     // from <visual>: boxes and cylinders (other kinds are rejected)
  std::vector<Shape> collisions;  // from <collision>, same kinds
};

/// The loaded robot: the link tree in topological order (parents before children), the arm's joint
/// limits, base limits, gripper, camera and lasers. Guarantees: the root is `base_link`, the 7 arm
/// joints named in the JSON exist and are revolute, and every named frame exists.
class RobotModel {
 public:
  /// Reads the robot JSON and the URDF it names (relative to the JSON's folder). Throws
  /// ScenarioError naming the JSON path or the URDF element.
  static RobotModel load(const std::string& json_path);

  const std::vector<RobotLink>& links() const { return links_; }
  /// Index into links() or -1.
  int linkIndex(const std::string& name) const;
  const RobotLink& link(const std::string& name) const;  // throws std::out_of_range

  const std::vector<std::string>& armJoints() const { return arm_joints_; }
  /// Index into links() of the child link of arm joint i.
  int armJointLink(int i) const { return arm_joint_links_[i]; }
  std::vector<double> armLower() const;
  std::vector<double> armUpper() const;
  std::vector<double> armMaxVelocity() const;
  const std::vector<double>& armMaxAccel() const { return arm_max_accel_; }
  const std::vector<double>& armHome() const { return arm_home_; }
  /// The arm posture a computed LookAtTable configuration is drawn near (its elbow and wrist
  /// branch); home when the robot JSON gives none.
  const std::vector<double>& armViewPosture() const { return arm_view_posture_; }

  /// Pose of every link in base_link for arm configuration q (size 7), indexed like links().
  std::vector<Eigen::Isometry3d> linkPosesInBase(const std::vector<double>& q) const;
  /// Pose of one frame in base_link for arm configuration q.
  Eigen::Isometry3d framePoseInBase(const std::string& frame, const std::vector<double>& q) const;

  const BaseLimits& baseLimits() const { return base_limits_; }
  const OdometryNoise& odometryNoise() const { return odometry_noise_; }
  Eigen::Vector2d footprint_m() const { return footprint_m_; }
  const GripperSpec& gripper() const { return gripper_; }
  const CameraSpec& camera() const { return camera_; }
  const std::vector<LaserSpec>& lasers() const { return lasers_; }
  const std::string& urdfPath() const { return urdf_path_; }
  const std::string& jsonPath() const { return json_path_; }

 private:
  std::vector<RobotLink> links_;
  std::vector<std::string> arm_joints_;
  std::vector<int> arm_joint_links_;
  std::vector<double> arm_max_accel_;
  std::vector<double> arm_home_;
  std::vector<double> arm_view_posture_;
  BaseLimits base_limits_;
  OdometryNoise odometry_noise_;
  Eigen::Vector2d footprint_m_ = Eigen::Vector2d(1.08, 0.63);
  GripperSpec gripper_;
  CameraSpec camera_;
  std::vector<LaserSpec> lasers_;
  std::string urdf_path_;
  std::string json_path_;
};

}  // namespace evb::sim
