// Reads the robot: the URDF link tree with urdfdom and the limits/sensors of kmr_iiwa.json.
#include "sim/robot_model.h"

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "sim/detail/json_reader.h"

namespace evb::sim {

namespace {

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

Shape toShape(const urdf::GeometrySharedPtr& geometry, const urdf::Pose& origin, const Rgb& color,
              const std::string& file, const std::string& where) {
  Shape s;
  s.X_BS = toIsometry(origin);
  s.color = color;
  if (!geometry) throw ScenarioError(file, where, "geometry missing");
  switch (geometry->type) {
    case urdf::Geometry::BOX: {
      auto box = std::static_pointer_cast<urdf::Box>(geometry);
      s.kind = Shape::Kind::kBox;
      s.half_extents_m = 0.5 * Eigen::Vector3d(box->dim.x, box->dim.y, box->dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      auto cyl = std::static_pointer_cast<urdf::Cylinder>(geometry);
      s.kind = Shape::Kind::kCylinder;
      s.radius_m = cyl->radius;
      s.length_m = cyl->length;
      break;
    }
    default:
      throw ScenarioError(file, where, "only box and cylinder geometry are supported");
  }
  return s;
}

}  // namespace

RobotModel RobotModel::load(const std::string& json_path) {
  using detail::JsonNode;
  nlohmann::json doc = JsonNode::parseFile(json_path);
  JsonNode root(doc, json_path, "");
  root.allowOnly({"urdf", "base", "arm", "gripper", "camera", "lasers"});
  RobotModel model;
  model.json_path_ = json_path;
  std::filesystem::path dir = std::filesystem::path(json_path).parent_path();
  model.urdf_path_ = (dir / root.string("urdf")).string();
  if (std::string problem = detail::assetFileProblem(model.urdf_path_); !problem.empty()) {
    root.at("urdf").fail(problem);
  }

  // --- URDF ----------------------------------------------------------------------------------
  urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDFFile(model.urdf_path_);
  if (!urdf_model) throw ScenarioError(model.urdf_path_, "", "urdfdom could not parse the URDF");
  urdf::LinkConstSharedPtr urdf_root = urdf_model->getRoot();
  JsonNode base = root.at("base");
  base.allowOnly({"link", "max_linear_speed_mps", "max_angular_speed_radps",
                  "max_linear_accel_mps2", "max_angular_accel_radps2", "footprint_m",
                  "odometry_noise"});
  std::string base_link = base.string("link");
  if (!urdf_root || urdf_root->name != base_link) {
    base.at("link").fail("the URDF's root link must be \"" + base_link + "\"");
  }
  std::deque<urdf::LinkConstSharedPtr> queue{urdf_root};
  while (!queue.empty()) {
    urdf::LinkConstSharedPtr l = queue.front();
    queue.pop_front();
    RobotLink link;
    link.name = l->name;
    std::string where = "link[@name='" + l->name + "']";
    if (l->parent_joint) {
      const urdf::Joint& j = *l->parent_joint;
      link.parent = j.parent_link_name;
      link.joint = j.name;
      link.X_PJ = toIsometry(j.parent_to_joint_origin_transform);
      if (j.type == urdf::Joint::FIXED) {
        link.joint_type = RobotLink::JointType::kFixed;
      } else if (j.type == urdf::Joint::REVOLUTE) {
        link.joint_type = RobotLink::JointType::kRevolute;
        link.axis = Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z).normalized();
        if (!j.limits) {
          throw ScenarioError(model.urdf_path_, "joint[@name='" + j.name + "']", "limits missing");
        }
        link.lower_rad = j.limits->lower;
        link.upper_rad = j.limits->upper;
        link.max_velocity_radps = j.limits->velocity;
      } else {
        throw ScenarioError(model.urdf_path_, "joint[@name='" + j.name + "']",
                            "only fixed and revolute joints are supported");
      }
    }
    if (l->inertial) {
      link.mass_kg = l->inertial->mass;
      Eigen::Isometry3d X_LI = toIsometry(l->inertial->origin);
      link.com_m = X_LI.translation();
      Eigen::Matrix3d I;
      I << l->inertial->ixx, l->inertial->ixy, l->inertial->ixz, l->inertial->ixy, l->inertial->iyy,
          l->inertial->iyz, l->inertial->ixz, l->inertial->iyz, l->inertial->izz;
      link.inertia_kgm2 = X_LI.linear() * I * X_LI.linear().transpose();
    }
    for (const auto& v : l->visual_array) {
      Rgb color;
      if (v->material)
        color = Rgb{v->material->color.r, v->material->color.g, v->material->color.b};
      link.visuals.push_back(toShape(v->geometry, v->origin, color, model.urdf_path_, where));
    }
    for (const auto& c : l->collision_array) {
      link.collisions.push_back(toShape(c->geometry, c->origin, Rgb{}, model.urdf_path_, where));
    }
    model.links_.push_back(link);
    for (const auto& child : l->child_links) queue.push_back(child);
  }

  // --- limits from the JSON -------------------------------------------------------------------
  model.base_limits_.max_linear_speed_mps = base.positive("max_linear_speed_mps");
  model.base_limits_.max_angular_speed_radps = base.positive("max_angular_speed_radps");
  model.base_limits_.max_linear_accel_mps2 = base.positive("max_linear_accel_mps2");
  model.base_limits_.max_angular_accel_radps2 = base.positive("max_angular_accel_radps2");
  model.footprint_m_ = base.at("footprint_m").vec2();
  JsonNode odo = base.at("odometry_noise");
  odo.allowOnly({"linear_per_m", "angular_per_rad", "angular_per_m"});
  model.odometry_noise_.linear_per_m = odo.at("linear_per_m").nonNegative();
  model.odometry_noise_.angular_per_rad = odo.at("angular_per_rad").nonNegative();
  model.odometry_noise_.angular_per_m = odo.at("angular_per_m").nonNegative();

  JsonNode arm = root.at("arm");
  arm.allowOnly({"joints", "max_accel_radps2", "home_rad", "view_posture_rad"});
  JsonNode joints = arm.at("joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    std::string name = joints.at(i).string();
    int found = -1;
    for (std::size_t k = 0; k < model.links_.size(); ++k) {
      if (model.links_[k].joint == name) found = static_cast<int>(k);
    }
    if (found < 0 || model.links_[found].joint_type != RobotLink::JointType::kRevolute) {
      joints.at(i).fail("no revolute joint \"" + name + "\" in " + model.urdf_path_);
    }
    model.arm_joints_.push_back(name);
    model.arm_joint_links_.push_back(found);
  }
  if (static_cast<int>(model.arm_joints_.size()) != kArmDof) {
    arm.at("joints").fail("expected " + std::to_string(kArmDof) + " arm joints");
  }
  model.arm_max_accel_ = arm.at("max_accel_radps2").numbers();
  model.arm_home_ = arm.at("home_rad").numbers();
  if (model.arm_max_accel_.size() != model.arm_joints_.size()) {
    arm.at("max_accel_radps2").fail("expected one value per joint");
  }
  if (model.arm_home_.size() != model.arm_joints_.size()) {
    arm.at("home_rad").fail("expected one value per joint");
  }
  model.arm_view_posture_ = model.arm_home_;
  if (arm.has("view_posture_rad")) {
    model.arm_view_posture_ = arm.at("view_posture_rad").numbers();
    if (model.arm_view_posture_.size() != model.arm_joints_.size()) {
      arm.at("view_posture_rad").fail("expected one value per joint");
    }
  }

  JsonNode g = root.at("gripper");
  g.allowOnly({"tool_frame", "payload_kg", "max_tilt_deg", "contact_tolerance_m", "cup_radius_m"});
  model.gripper_.tool_frame = g.string("tool_frame");
  model.gripper_.payload_kg = g.positive("payload_kg");
  model.gripper_.max_tilt_deg = g.positive("max_tilt_deg");
  model.gripper_.contact_tolerance_m = g.positive("contact_tolerance_m");
  model.gripper_.cup_radius_m = g.positive("cup_radius_m");
  if (model.linkIndex(model.gripper_.tool_frame) < 0) {
    g.at("tool_frame").fail("no link \"" + model.gripper_.tool_frame + "\" in the URDF");
  }

  JsonNode cam = root.at("camera");
  cam.allowOnly({"frame", "width", "height", "fx", "fy", "cx", "cy", "min_depth_m", "max_depth_m",
                 "depth_noise_coeff", "rate_hz"});
  model.camera_.frame = cam.string("frame");
  if (model.linkIndex(model.camera_.frame) < 0) {
    cam.at("frame").fail("no link \"" + model.camera_.frame + "\" in the URDF");
  }
  CameraIntrinsics& K = model.camera_.intrinsics;
  K.width = cam.at("width").integer();
  K.height = cam.at("height").integer();
  K.fx = cam.positive("fx");
  K.fy = cam.positive("fy");
  K.cx = cam.number("cx");
  K.cy = cam.number("cy");
  K.min_depth_m = cam.positive("min_depth_m");
  K.max_depth_m = cam.positive("max_depth_m");
  model.camera_.depth_noise_coeff = cam.at("depth_noise_coeff").nonNegative();
  model.camera_.rate_hz = cam.positive("rate_hz");

  JsonNode lasers = root.at("lasers");
  for (std::size_t i = 0; i < lasers.size(); ++i) {
    JsonNode l = lasers.at(i);
    l.allowOnly({"frame", "beams", "fov_deg", "rate_hz", "range_min_m", "range_max_m",
                 "range_noise_sigma_m"});
    LaserSpec spec;
    spec.frame = l.string("frame");
    if (model.linkIndex(spec.frame) < 0) {
      l.at("frame").fail("no link \"" + spec.frame + "\" in the URDF");
    }
    spec.beams = l.at("beams").integer();
    spec.fov_rad = l.positive("fov_deg") * M_PI / 180.0;
    spec.rate_hz = l.positive("rate_hz");
    spec.range_min_m = l.positive("range_min_m");
    spec.range_max_m = l.positive("range_max_m");
    spec.range_noise_sigma_m = l.at("range_noise_sigma_m").nonNegative();
    spec.X_BL = model.framePoseInBase(spec.frame, model.arm_home_);
    model.lasers_.push_back(spec);
  }
  return model;
}

int RobotModel::linkIndex(const std::string& name) const {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

const RobotLink& RobotModel::link(const std::string& name) const {
  int i = linkIndex(name);
  if (i < 0) throw std::out_of_range("no robot link " + name);
  return links_[i];
}

std::vector<double> RobotModel::armLower() const {
  std::vector<double> out;
  for (int i : arm_joint_links_) out.push_back(links_[i].lower_rad);
  return out;
}

std::vector<double> RobotModel::armUpper() const {
  std::vector<double> out;
  for (int i : arm_joint_links_) out.push_back(links_[i].upper_rad);
  return out;
}

std::vector<double> RobotModel::armMaxVelocity() const {
  std::vector<double> out;
  for (int i : arm_joint_links_) out.push_back(links_[i].max_velocity_radps);
  return out;
}

std::vector<Eigen::Isometry3d> RobotModel::linkPosesInBase(const std::vector<double>& q) const {
  std::vector<Eigen::Isometry3d> X(links_.size(), Eigen::Isometry3d::Identity());
  std::map<int, double> joint_q;
  for (std::size_t i = 0; i < arm_joint_links_.size() && i < q.size(); ++i) {
    joint_q[arm_joint_links_[i]] = q[i];
  }
  for (std::size_t k = 1; k < links_.size(); ++k) {
    const RobotLink& l = links_[k];
    int parent = linkIndex(l.parent);
    Eigen::Isometry3d X_PC = l.X_PJ;
    if (l.joint_type == RobotLink::JointType::kRevolute) {
      auto it = joint_q.find(static_cast<int>(k));
      double angle = it == joint_q.end() ? 0.0 : it->second;
      X_PC = X_PC * Eigen::AngleAxisd(angle, l.axis);
    }
    X[k] = X[parent] * X_PC;
  }
  return X;
}

Eigen::Isometry3d RobotModel::framePoseInBase(const std::string& frame,
                                              const std::vector<double>& q) const {
  int i = linkIndex(frame);
  if (i < 0) throw std::out_of_range("no robot frame " + frame);
  return linkPosesInBase(q)[i];
}

}  // namespace evb::sim
