// Kinematics: the robot model's link tree flattened into parent-indexed links, FK by one pass over
// the links, and a damped-least-squares IK with joint limits, a null-space pull and several seeds.
#include "planning/kinematics.h"

#include <spdlog/spdlog.h>

#include <Eigen/SVD>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "planning/planning_error.h"

namespace evb::planning {
namespace {

constexpr const char* kToolLinkName = "suction_cup";
constexpr const char* kCameraLinkName = "camera_optical_frame";

}  // namespace

Kinematics::Kinematics(const sim::RobotModel& robot) {
  const std::vector<sim::RobotLink>& robot_links = robot.links();
  const std::string& urdf_path = robot.urdfPath();
  // Depth-first flattening keeps parents before children (the robot model lists its links
  // breadth-first, children in the URDF's order).
  std::function<void(std::size_t, int)> add = [&](std::size_t index, int parent) {
    const sim::RobotLink& link = robot_links[index];
    RobotLink out;
    out.name = link.name;
    out.parent = parent;
    out.X_PL = link.X_PJ;
    if (link.joint_type == sim::RobotLink::JointType::kRevolute) {
      out.axis_L = link.axis;
      out.joint = -2;  // movable; the arm index is assigned below from the tool chain
    }
    for (const sim::Shape& collision : link.collisions) {
      sim::Shape shape = collision;
      shape.color = sim::Rgb{};
      out.collision.push_back(shape);
    }
    const int self = static_cast<int>(links_.size());
    links_.push_back(std::move(out));
    for (std::size_t child = 0; child < robot_links.size(); ++child) {
      if (robot_links[child].parent == link.name && !robot_links[child].joint.empty()) {
        add(child, self);
      }
    }
  };
  if (robot_links.empty()) throw PlanningError(urdf_path + ": the robot has no links");
  add(0, -1);

  tool_link_ = linkIndex(kToolLinkName);
  camera_link_ = linkIndex(kCameraLinkName);
  if (tool_link_ < 0) throw PlanningError(urdf_path + ": no link named '" + kToolLinkName + "'");
  if (camera_link_ < 0)
    throw PlanningError(urdf_path + ": no link named '" + kCameraLinkName + "'");

  // The arm joints are the movable joints from the root to the tool, in chain order.
  std::vector<int> chain;
  for (int l = tool_link_; l >= 0; l = links_[l].parent) chain.push_back(l);
  std::reverse(chain.begin(), chain.end());
  for (int l : chain) {
    if (links_[l].joint == -2) {
      links_[l].joint = static_cast<int>(joint_link_.size());
      joint_link_.push_back(l);
      joint_names_.push_back(robot.link(links_[l].name).joint);
    }
  }
  for (const auto& link : links_)
    if (link.joint == -2)
      throw PlanningError(urdf_path + ": movable joint of link '" + link.name +
                          "' is off the arm chain (not supported)");
  if (static_cast<int>(joint_link_.size()) != kArmDof)
    throw PlanningError(urdf_path + ": expected " + std::to_string(kArmDof) +
                        " revolute joints from the root to '" + kToolLinkName + "', found " +
                        std::to_string(joint_link_.size()));
  for (int j = 0; j < kArmDof; ++j) {
    const sim::RobotLink& link = robot.link(links_[joint_link_[j]].name);
    limits_.lower_rad[j] = link.lower_rad;
    limits_.upper_rad[j] = link.upper_rad;
    limits_.max_velocity_radps[j] = link.max_velocity_radps;
    if (!(link.max_velocity_radps > 0.0) || !(link.upper_rad > link.lower_rad))
      throw PlanningError(urdf_path + ": joint '" + joint_names_[j] +
                          "' needs lower < upper and velocity > 0");
    if (robot.armJoints()[j] != joint_names_[j])
      throw PlanningError(robot.jsonPath() + ": /arm/joints/" + std::to_string(j) + " is '" +
                          robot.armJoints()[j] + "', the URDF chain has '" + joint_names_[j] + "'");
    limits_.max_accel_radps2[j] = robot.armMaxAccel()[j];
  }
}

int Kinematics::linkIndex(std::string_view name) const {
  for (std::size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == name) return static_cast<int>(i);
  return -1;
}

ArmConfig Kinematics::leverArms(double payload_radius_m) const {
  ArmConfig lever = ArmConfig::Zero();
  for (int j = 0; j < kArmDof; ++j) {
    const int joint_link = joint_link_[j];
    for (std::size_t l = 0; l < links_.size(); ++l) {
      // Path length from joint j's origin to link l's origin, if l is at or below the joint.
      double path = 0.0;
      int k = static_cast<int>(l);
      while (k >= 0 && k != joint_link) {
        path += links_[k].X_PL.translation().norm();
        k = links_[k].parent;
      }
      if (k != joint_link) continue;
      double reach = path;
      for (const auto& shape : links_[l].collision)
        reach = std::max(reach, path + shape.X_BS.translation().norm() + boundingRadius(shape));
      if (static_cast<int>(l) == tool_link_) reach = std::max(reach, path + payload_radius_m);
      lever[j] = std::max(lever[j], reach);
    }
  }
  return lever;
}

void Kinematics::linkPoses(const ArmConfig& q, std::vector<Eigen::Isometry3d>& X_BL) const {
  X_BL.resize(links_.size());
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const RobotLink& link = links_[i];
    Eigen::Isometry3d X_PL = link.X_PL;
    if (link.joint >= 0) X_PL.rotate(Eigen::AngleAxisd(q[link.joint], link.axis_L));
    X_BL[i] = link.parent >= 0 ? X_BL[link.parent] * X_PL : X_PL;
  }
}

Eigen::Isometry3d Kinematics::linkPose(const ArmConfig& q, int link) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int l = link; l >= 0; l = links_[l].parent) {
    Eigen::Isometry3d X_PL = links_[l].X_PL;
    if (links_[l].joint >= 0) X_PL.rotate(Eigen::AngleAxisd(q[links_[l].joint], links_[l].axis_L));
    X = X_PL * X;
  }
  return X;
}

Eigen::Matrix<double, 6, kArmDof> Kinematics::jacobian(const ArmConfig& q, int link) const {
  std::vector<Eigen::Isometry3d> X_BL;
  linkPoses(q, X_BL);
  Eigen::Matrix<double, 6, kArmDof> J = Eigen::Matrix<double, 6, kArmDof>::Zero();
  const Eigen::Vector3d p_BT = X_BL[link].translation();
  for (int j = 0; j < kArmDof; ++j) {
    // Only joints that are ancestors of the link move it.
    int k = link;
    while (k >= 0 && k != joint_link_[j]) k = links_[k].parent;
    if (k < 0) continue;
    const Eigen::Isometry3d& X_BJ = X_BL[joint_link_[j]];
    const Eigen::Vector3d w = X_BJ.linear() * links_[joint_link_[j]].axis_L;
    J.block<3, 1>(0, j) = w;
    J.block<3, 1>(3, j) = w.cross(p_BT - X_BJ.translation());
  }
  return J;
}

bool Kinematics::withinLimits(const ArmConfig& q, double tolerance_rad) const {
  return q.allFinite() && ((q - limits_.lower_rad).array() >= -tolerance_rad).all() &&
         ((limits_.upper_rad - q).array() >= -tolerance_rad).all();
}

ArmConfig Kinematics::clampToLimits(const ArmConfig& q) const {
  return q.cwiseMax(limits_.lower_rad).cwiseMin(limits_.upper_rad);
}

bool Kinematics::solveFromSeed(const Eigen::Isometry3d& X_BT, const ArmConfig& seed,
                               const ArmConfig& q_ref, const IkOptions& options, int link,
                               ArmConfig& q, double& pos_err, double& rot_err) const {
  // Stay a hair inside the limits so that a solution is never rejected by a later bound check.
  const ArmConfig lower = limits_.lower_rad.array() + 1e-6;
  const ArmConfig upper = limits_.upper_rad.array() - 1e-6;
  const Eigen::Vector3d z_target = X_BT.linear().col(2);
  // Rotation errors are weighted like a displacement at this radius (m per rad).
  constexpr double kRotWeight = 0.3;

  // Task error e (weighted, rotation rows first) and its Jacobian at q.
  const auto evaluate = [&](const ArmConfig& qe, Eigen::Matrix<double, 6, 1>& e,
                            Eigen::Matrix<double, 6, kArmDof>* J, double& perr, double& rerr) {
    const Eigen::Isometry3d X = linkPose(qe, link);
    e.tail<3>() = X_BT.translation() - X.translation();
    perr = e.tail<3>().norm();
    const Eigen::Vector3d z = X.linear().col(2);
    if (options.free_axis_rotation) {
      e.head<3>() = z.cross(z_target);
      rerr = angleBetween(z, z_target);
      if (rerr > M_PI / 2) e.head<3>() = e.head<3>().normalized();  // far side: full-speed turn
    } else {
      const Eigen::AngleAxisd aa(X_BT.linear() * X.linear().transpose());
      e.head<3>() = aa.angle() * aa.axis();
      rerr = std::abs(aa.angle());
    }
    e.head<3>() *= kRotWeight;
    if (J) {
      *J = jacobian(qe, link);
      // With a round cup the rotation about the tool axis is free: drop it from the task.
      if (options.free_axis_rotation)
        J->topRows<3>() = (Eigen::Matrix3d::Identity() - z * z.transpose()) * J->topRows<3>();
      J->topRows<3>() *= kRotWeight;
    }
  };

  q = seed.cwiseMax(lower).cwiseMin(upper);
  Eigen::Matrix<double, 6, 1> e;
  Eigen::Matrix<double, 6, kArmDof> J;
  evaluate(q, e, &J, pos_err, rot_err);
  double cost = e.squaredNorm();
  double lambda = options.damping * options.damping;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (pos_err < options.position_tolerance_m && rot_err < options.orientation_tolerance_rad)
      return true;
    // Levenberg-Marquardt: damped Gauss-Newton step, damping adapted to the progress made.
    const Eigen::Matrix<double, kArmDof, kArmDof> JtJ = J.transpose() * J;
    const ArmConfig g = J.transpose() * e;
    bool improved = false;
    for (int attempt = 0; attempt < 6 && !improved; ++attempt) {
      Eigen::Matrix<double, kArmDof, kArmDof> A = JtJ;
      A.diagonal().array() += lambda;
      ArmConfig dq = A.ldlt().solve(g);
      // A gentle pull towards the reference in the (approximate) null space of the task.
      const Eigen::Matrix<double, kArmDof, kArmDof> N =
          Eigen::Matrix<double, kArmDof, kArmDof>::Identity() - A.ldlt().solve(JtJ);
      dq += N * (options.nullspace_gain * (q_ref - q));
      const double max_step = dq.cwiseAbs().maxCoeff();
      if (max_step > 0.5) dq *= 0.5 / max_step;
      const ArmConfig q_new = (q + dq).cwiseMax(lower).cwiseMin(upper);
      Eigen::Matrix<double, 6, 1> e_new;
      double perr = 0.0, rerr = 0.0;
      evaluate(q_new, e_new, nullptr, perr, rerr);
      const double cost_new = e_new.squaredNorm();
      if (cost_new < cost) {
        q = q_new;
        cost = cost_new;
        lambda = std::max(lambda * 0.3, 1e-8);
        improved = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) return false;  // stuck in a local minimum (often at a joint limit)
    evaluate(q, e, &J, pos_err, rot_err);
  }
  return pos_err < options.position_tolerance_m && rot_err < options.orientation_tolerance_rad;
}

IkResult Kinematics::solveIk(const Eigen::Isometry3d& X_BT, const ArmConfig& q_ref,
                             const IkOptions& options,
                             const std::function<bool(const ArmConfig&)>& accept, int link) const {
  if (link < 0) link = tool_link_;
  IkResult result;
  if (!X_BT.matrix().allFinite() || !q_ref.allFinite()) return result;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double best = std::numeric_limits<double>::infinity();
  for (int s = 0; s < options.max_seeds && result.solutions_found < options.max_solutions; ++s) {
    ArmConfig seed = q_ref;
    if (s > 0)
      for (int j = 0; j < kArmDof; ++j)
        seed[j] = limits_.lower_rad[j] + unit(rng) * (limits_.upper_rad[j] - limits_.lower_rad[j]);
    ++result.seeds_tried;
    ArmConfig q;
    double pos_err = 0.0, rot_err = 0.0;
    if (!solveFromSeed(X_BT, seed, q_ref, options, link, q, pos_err, rot_err)) continue;
    if (accept && !accept(q)) {
      ++result.converged_rejected;
      continue;
    }
    ++result.solutions_found;
    const double d = (q - q_ref).norm();
    if (d < best) {
      best = d;
      result.ok = true;
      result.q = q;
      result.position_error_m = pos_err;
      result.orientation_error_rad = rot_err;
    }
  }
  return result;
}

}  // namespace evb::planning
