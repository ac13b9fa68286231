// Kinematics: the URDF tree flattened into parent-indexed links, FK by one pass over the links,
// and a damped-least-squares IK with joint limits, a null-space pull and several seeds.
#include "planning/kinematics.h"

#include <spdlog/spdlog.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/SVD>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "planning/planning_error.h"

namespace evb::planning {
namespace {

constexpr const char* kToolLinkName = "suction_cup";
constexpr const char* kCameraLinkName = "camera_optical_frame";

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

}  // namespace

Kinematics::Kinematics(const std::string& urdf_path, const std::string& limits_json_path) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(urdf_path);
  if (!model) throw PlanningError(urdf_path + ": not a readable URDF robot description");
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) throw PlanningError(urdf_path + ": the URDF has no root link");

  // Depth-first flattening keeps parents before children.
  std::function<void(const urdf::LinkConstSharedPtr&, int)> add =
      [&](const urdf::LinkConstSharedPtr& link, int parent) {
        RobotLink out;
        out.name = link->name;
        out.parent = parent;
        if (const auto& joint = link->parent_joint) {
          out.X_PL = toIsometry(joint->parent_to_joint_origin_transform);
          if (joint->type == urdf::Joint::REVOLUTE || joint->type == urdf::Joint::CONTINUOUS) {
            out.axis_L = Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z).normalized();
            out.joint = -2;  // movable; the arm index is assigned below from the tool chain
          } else if (joint->type != urdf::Joint::FIXED) {
            throw PlanningError(urdf_path + ": joint '" + joint->name +
                                "' is neither revolute nor fixed (only those are supported)");
          }
        }
        for (const auto& collision : link->collision_array) {
          if (!collision || !collision->geometry) continue;
          sim::Shape shape;
          shape.X_BS = toIsometry(collision->origin);
          if (const auto box = std::dynamic_pointer_cast<urdf::Box>(collision->geometry)) {
            shape.kind = sim::Shape::Kind::kBox;
            shape.half_extents_m = 0.5 * Eigen::Vector3d(box->dim.x, box->dim.y, box->dim.z);
          } else if (const auto cyl =
                         std::dynamic_pointer_cast<urdf::Cylinder>(collision->geometry)) {
            shape.kind = sim::Shape::Kind::kCylinder;
            shape.radius_m = cyl->radius;
            shape.length_m = cyl->length;
          } else {
            throw PlanningError(urdf_path + ": link '" + link->name +
                                "' has a collision geometry other than box or cylinder");
          }
          out.collision.push_back(shape);
        }
        const int index = static_cast<int>(links_.size());
        links_.push_back(std::move(out));
        for (const auto& child : link->child_links) add(child, index);
      };
  add(root, -1);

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
      joint_names_.push_back(model->getLink(links_[l].name)->parent_joint->name);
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
    const auto joint = model->getJoint(joint_names_[j]);
    if (!joint->limits)
      throw PlanningError(urdf_path + ": joint '" + joint_names_[j] + "' has no <limit>");
    limits_.lower_rad[j] = joint->limits->lower;
    limits_.upper_rad[j] = joint->limits->upper;
    limits_.max_velocity_radps[j] = joint->limits->velocity;
    if (!(joint->limits->velocity > 0.0) || !(joint->limits->upper > joint->limits->lower))
      throw PlanningError(urdf_path + ": joint '" + joint_names_[j] +
                          "' needs lower < upper and velocity > 0");
  }

  std::ifstream in(limits_json_path);
  if (!in) throw PlanningError(limits_json_path + ": cannot open the robot limits file");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw PlanningError(limits_json_path + ": invalid JSON: " + e.what());
  }
  const auto accel = json.value("/arm/max_accel_radps2"_json_pointer, nlohmann::json());
  if (!accel.is_array() || accel.size() != kArmDof)
    throw PlanningError(limits_json_path + ": /arm/max_accel_radps2 must be an array of 7 numbers");
  for (int j = 0; j < kArmDof; ++j) {
    if (!accel[j].is_number() || !(accel[j].get<double>() > 0.0))
      throw PlanningError(limits_json_path + ": /arm/max_accel_radps2/" + std::to_string(j) +
                          " must be a positive number");
    limits_.max_accel_radps2[j] = accel[j].get<double>();
  }
  const auto names = json.value("/arm/joints"_json_pointer, nlohmann::json());
  if (names.is_array() && names.size() == kArmDof)
    for (int j = 0; j < kArmDof; ++j)
      if (names[j] != joint_names_[j])
        throw PlanningError(limits_json_path + ": /arm/joints/" + std::to_string(j) + " is '" +
                            names[j].dump() + "', the URDF chain has '" + joint_names_[j] + "'");
}

Kinematics Kinematics::fromSourceRoot(const std::string& source_root) {
  return Kinematics(source_root + "/assets/robot/kmr_iiwa.urdf",
                    source_root + "/assets/robot/kmr_iiwa.json");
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
