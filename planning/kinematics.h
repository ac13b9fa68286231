// Forward and inverse kinematics of the KMR iiwa arm, from the loaded robot model.
// All poses are in the base frame B (base_link) unless a name says otherwise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "planning/arm_types.h"
#include "sim/robot_model.h"
#include "sim/types.h"

namespace evb::planning {

/// One link of the robot's kinematic tree: fixed origin X_PL in its parent (the joint origin),
/// rotated by arm joint `joint` (-1 for a fixed joint) about `axis_L`, and its collision shapes.
struct RobotLink {
  std::string name;
  int parent = -1;  // index into Kinematics::links(); -1 for the root
  Eigen::Isometry3d X_PL = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis_L = Eigen::Vector3d::UnitZ();
  int joint = -1;  // arm joint index 0..6, or -1 when rigidly attached to the parent
  std::vector<sim::Shape> collision;  // boxes and cylinders in the link frame
};

/// Options of the damped-least-squares IK.
struct IkOptions {
  int max_iterations = 150;
  double position_tolerance_m = 1e-4;
  double orientation_tolerance_rad = 1e-3;
  double damping = 0.02;            // DLS damping lambda
  double nullspace_gain = 0.2;      // pull towards the reference configuration in the null space
  int max_seeds = 24;               // reference first, then seeded random configurations
  int max_solutions = 3;            // stop after this many accepted solutions, return the closest
  bool free_axis_rotation = false;  // only the tool's z axis direction matters (round cup)
  std::uint64_t seed = 1;
};

/// The outcome of an IK query: the accepted solution closest to the reference, if any.
struct IkResult {
  bool ok = false;
  ArmConfig q = ArmConfig::Zero();
  double position_error_m = 0.0;
  double orientation_error_rad = 0.0;
  int seeds_tried = 0;
  int solutions_found = 0;     // converged and accepted
  int converged_rejected = 0;  // converged but refused by the acceptance test (e.g. collision)
};

/// The arm's kinematic tree from the URDF: FK for every link, the tool frame E (`suction_cup`) and
/// the camera frame C (`camera_optical_frame`), the tool Jacobian and a multi-seed DLS IK that
/// respects the joint limits. Immutable after construction, so safe to share between threads.
class Kinematics {
 public:
  /// The arm of a loaded robot (sim::RobotModel reads the URDF and the robot JSON once); throws
  /// PlanningError when the tool or camera frame is missing or the arm chain is not 7 revolute
  /// joints in the JSON's order.
  explicit Kinematics(const sim::RobotModel& robot);

  const std::vector<RobotLink>& links() const { return links_; }
  /// Index of a link by name, or -1.
  int linkIndex(std::string_view name) const;
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  const ArmLimits& limits() const { return limits_; }
  int toolLink() const { return tool_link_; }
  int cameraLink() const { return camera_link_; }
  /// Upper bound (m) on how far any point of the robot distal to joint j (and a held object
  /// within `payload_radius_m` of the tool frame) moves per radian of joint j.
  ArmConfig leverArms(double payload_radius_m) const;

  /// X_BL of every link (index as links()).
  void linkPoses(const ArmConfig& q, std::vector<Eigen::Isometry3d>& X_BL) const;
  Eigen::Isometry3d linkPose(const ArmConfig& q, int link) const;
  Eigen::Isometry3d toolPose(const ArmConfig& q) const { return linkPose(q, tool_link_); }
  Eigen::Isometry3d cameraPose(const ArmConfig& q) const { return linkPose(q, camera_link_); }
  /// Geometric Jacobian of `link`'s origin in B: rows 0-2 angular velocity, rows 3-5 linear.
  Eigen::Matrix<double, 6, kArmDof> jacobian(const ArmConfig& q, int link) const;

  /// IK for the pose X_BT of `link` (the tool by default): the accepted solution closest to q_ref.
  /// `accept` may reject converged solutions (e.g. in collision); empty accepts all.
  IkResult solveIk(const Eigen::Isometry3d& X_BT, const ArmConfig& q_ref,
                   const IkOptions& options = {},
                   const std::function<bool(const ArmConfig&)>& accept = {}, int link = -1) const;

  bool withinLimits(const ArmConfig& q, double tolerance_rad = 1e-9) const;
  ArmConfig clampToLimits(const ArmConfig& q) const;

 private:
  bool solveFromSeed(const Eigen::Isometry3d& X_BT, const ArmConfig& seed, const ArmConfig& q_ref,
                     const IkOptions& options, int link, ArmConfig& q, double& pos_err,
                     double& rot_err) const;

  std::vector<RobotLink> links_;  // topological order: parents before children
  std::vector<std::string> joint_names_;
  std::vector<int> joint_link_;  // link index whose parent joint is arm joint j
  ArmLimits limits_;
  int tool_link_ = -1;
  int camera_link_ = -1;
};

}  // namespace evb::planning
