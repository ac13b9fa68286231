// CollisionModel on FCL: per-shape collision objects for the robot (plain and margin-inflated), a
// dynamic AABB tree for the world, and an explicit list of self-collision pairs.
#include "planning/collision_model.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>

namespace evb::planning {
namespace {

using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

// FCL bounds a rotated object by the cube around its bounding sphere, which lets most robot link
// pairs through to GJK; robot objects get their exact box/cylinder AABB instead.
class RobotObject : public fcl::CollisionObjectd {
 public:
  RobotObject(const sim::Shape& shape, double inflate_m)
      : fcl::CollisionObject<double>(makeGeometryFor(shape, inflate_m)), kind_(shape.kind) {
    half_ = (shape.half_extents_m.array() + inflate_m).matrix();
    radius_ = shape.radius_m + inflate_m;
    half_length_ = 0.5 * shape.length_m + inflate_m;
  }
  void place(const Eigen::Isometry3d& X_WS) {
    setTransform(X_WS);
    const Eigen::Matrix3d& R = X_WS.linear();
    Eigen::Vector3d extent;
    if (kind_ == sim::Shape::Kind::kBox) {
      extent = R.cwiseAbs() * half_;
    } else if (kind_ == sim::Shape::Kind::kCylinder) {
      const Eigen::Vector3d a = R.col(2);
      for (int i = 0; i < 3; ++i)
        extent[i] =
            radius_ * std::sqrt(std::max(0.0, 1.0 - a[i] * a[i])) + half_length_ * std::abs(a[i]);
    } else {
      computeAABB();
      return;
    }
    aabb.min_ = X_WS.translation() - extent;
    aabb.max_ = X_WS.translation() + extent;
  }
  static GeometryPtr makeGeometryFor(const sim::Shape& shape, double inflate_m);

 private:
  sim::Shape::Kind kind_;
  Eigen::Vector3d half_ = Eigen::Vector3d::Zero();
  double radius_ = 0.0;
  double half_length_ = 0.0;
};

// An FCL geometry for a shape, grown by `inflate_m` on every side (boxes and cylinders only;
// meshes are used as they are).
GeometryPtr makeGeometry(const sim::Shape& shape, double inflate_m) {
  switch (shape.kind) {
    case sim::Shape::Kind::kBox: {
      const Eigen::Vector3d size = 2.0 * (shape.half_extents_m.array() + inflate_m).matrix();
      return std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
    }
    case sim::Shape::Kind::kCylinder:
      return std::make_shared<fcl::Cylinderd>(shape.radius_m + inflate_m,
                                              shape.length_m + 2.0 * inflate_m);
    case sim::Shape::Kind::kMesh: {
      auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      if (!shape.mesh) return nullptr;
      std::vector<Eigen::Vector3d> vertices;
      std::vector<fcl::Triangle> triangles;
      for (const auto& v : shape.mesh->vertices) vertices.push_back(v.cast<double>());
      for (const auto& t : shape.mesh->triangles) triangles.emplace_back(t.x(), t.y(), t.z());
      model->beginModel();
      model->addSubModel(vertices, triangles);
      model->endModel();
      return model;
    }
  }
  return nullptr;
}

fcl::CollisionRequestd makeRequest() {
  fcl::CollisionRequestd request;
  // FCL's own GJK is several times faster than libccd's for box/cylinder pairs.
  request.gjk_solver_type = fcl::GST_INDEP;
  return request;
}

GeometryPtr RobotObject::makeGeometryFor(const sim::Shape& shape, double inflate_m) {
  return makeGeometry(shape, inflate_m);
}

}  // namespace

struct CollisionModel::Impl {
  // One robot (or held-part) shape: plain geometry for self checks, inflated for the world.
  struct RobotShape {
    int link = -1;  // index into kinematics.links(); the tool link for held-part shapes
    Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();
    std::unique_ptr<RobotObject> plain;
    std::unique_ptr<RobotObject> inflated;
  };
  struct WorldShape {
    int body_id = -1;
    std::string name;
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  struct CallbackData {
    const std::vector<int>* ignored = nullptr;
    bool collided = false;
    const WorldShape* hit = nullptr;
    double min_distance = std::numeric_limits<double>::infinity();
  };

  Impl(const Kinematics& k, CollisionOptions o)
      : kin(k), options(o), cup_link(kin.links()[kin.toolLink()].parent) {}

  Kinematics kin;
  CollisionOptions options;
  std::vector<RobotShape> robot;                // arm, base and gripper shapes
  std::vector<std::pair<int, int>> self_pairs;  // indices into robot
  std::vector<bool> robot_checks_world;         // per robot shape (false for the base)
  std::vector<RobotShape> held;                 // the held part's shapes (link = tool link)
  std::vector<int> held_checks_robot;           // robot shapes the held part may hit
  int cup_link = -1;  // the link carrying the tool frame: the cup that touches the grasped part
  int held_body_id = -1;
  double held_radius = 0.0;
  std::vector<WorldShape> world;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager;
  sim::Pose2 base;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  mutable std::vector<Eigen::Isometry3d> X_BL;  // scratch

  // Index of the link whose (movable) parent joint moves link l, or the root.
  int movingGroup(int l) const {
    const auto& links = kin.links();
    while (links[l].joint < 0 && links[l].parent >= 0) l = links[l].parent;
    return l;
  }
  bool adjacent(int link_a, int link_b) const {
    const int ga = movingGroup(link_a), gb = movingGroup(link_b);
    if (ga == gb) return true;
    const auto& links = kin.links();
    const int pa = links[ga].parent >= 0 ? movingGroup(links[ga].parent) : -1;
    const int pb = links[gb].parent >= 0 ? movingGroup(links[gb].parent) : -1;
    return pa == gb || pb == ga;
  }

  void buildRobot() {
    const auto& links = kin.links();
    const int base_group = movingGroup(0);
    for (std::size_t l = 0; l < links.size(); ++l) {
      for (const auto& shape : links[l].collision) {
        RobotShape rs;
        rs.link = static_cast<int>(l);
        rs.X_LS = shape.X_BS;
        rs.plain = std::make_unique<RobotObject>(shape, 0.0);
        rs.inflated = std::make_unique<RobotObject>(shape, options.margin_m);
        robot.push_back(std::move(rs));
        robot_checks_world.push_back(movingGroup(static_cast<int>(l)) != base_group);
      }
    }
    for (std::size_t a = 0; a < robot.size(); ++a)
      for (std::size_t b = a + 1; b < robot.size(); ++b)
        if (!adjacent(robot[a].link, robot[b].link))
          self_pairs.emplace_back(static_cast<int>(a), static_cast<int>(b));
  }

  void place(const ArmConfig& q) const {
    kin.linkPoses(q, X_BL);
    for (const auto& rs : robot) {
      const Eigen::Isometry3d X_WS = X_WB * X_BL[rs.link] * rs.X_LS;
      rs.plain->place(X_WS);
      rs.inflated->place(X_WS);
    }
    for (const auto& hs : held) {
      const Eigen::Isometry3d X_WS = X_WB * X_BL[hs.link] * hs.X_LS;
      hs.plain->place(X_WS);
      hs.inflated->place(X_WS);
    }
  }

  static bool collideCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata) {
    auto* data = static_cast<CallbackData*>(cdata);
    if (data->collided) return true;
    // The world objects carry their WorldShape as user data; the query object carries none.
    const auto* ws =
        static_cast<const WorldShape*>(o1->getUserData() ? o1->getUserData() : o2->getUserData());
    if (ws && data->ignored &&
        std::find(data->ignored->begin(), data->ignored->end(), ws->body_id) !=
            data->ignored->end())
      return false;
    fcl::CollisionResultd result;
    fcl::collide(o1, o2, makeRequest(), result);
    if (result.isCollision()) {
      data->collided = true;
      data->hit = ws;
    }
    return data->collided;
  }

  static bool distanceCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata,
                               double& dist) {
    auto* data = static_cast<CallbackData*>(cdata);
    const auto* ws =
        static_cast<const WorldShape*>(o1->getUserData() ? o1->getUserData() : o2->getUserData());
    if (ws && data->ignored &&
        std::find(data->ignored->begin(), data->ignored->end(), ws->body_id) !=
            data->ignored->end())
      return false;
    fcl::DistanceRequestd request;
    fcl::DistanceResultd result;
    fcl::distance(o1, o2, request, result);
    data->min_distance = std::min(data->min_distance, result.min_distance);
    dist = data->min_distance;
    return dist <= 0.0;
  }

  std::vector<int> ignoredFor(const CheckOptions& check) const {
    std::vector<int> ignored = check.ignored_body_ids;
    if (held_body_id >= 0) ignored.push_back(held_body_id);
    return ignored;
  }

  // Returns the first contact; `names` only when asked (findContact) to keep isValid cheap.
  bool firstContact(const ArmConfig& q, const CheckOptions& check, Contact* contact) const {
    place(q);
    const auto& links = kin.links();
    if (check.check_self) {
      const fcl::CollisionRequestd request = makeRequest();
      for (const auto& [a, b] : self_pairs) {
        // Most pairs are far apart: the AABBs (already computed by place()) reject them cheaply.
        if (!robot[a].plain->getAABB().overlap(robot[b].plain->getAABB())) continue;
        fcl::CollisionResultd result;
        if (fcl::collide(robot[a].plain.get(), robot[b].plain.get(), request, result)) {
          if (contact) *contact = {links[robot[a].link].name, links[robot[b].link].name};
          return true;
        }
      }
      if (check.check_held_part) {
        for (const auto& hs : held)
          for (int r : held_checks_robot) {
            if (!hs.plain->getAABB().overlap(robot[r].plain->getAABB())) continue;
            fcl::CollisionResultd result;
            if (fcl::collide(hs.plain.get(), robot[r].plain.get(), request, result)) {
              if (contact) *contact = {"held_part", links[robot[r].link].name};
              return true;
            }
          }
      }
    }
    if (!manager) return false;
    const std::vector<int> ignored = ignoredFor(check);
    std::vector<int> ignored_by_cup = ignored;
    ignored_by_cup.insert(ignored_by_cup.end(), check.cup_contact_body_ids.begin(),
                          check.cup_contact_body_ids.end());
    const auto query = [&](const RobotShape& rs, const std::string& name) {
      CallbackData data;
      data.ignored = rs.link == cup_link ? &ignored_by_cup : &ignored;
      manager->collide(check.use_margin ? rs.inflated.get() : rs.plain.get(), &data,
                       &Impl::collideCallback);
      if (data.collided && contact) *contact = {name, data.hit ? data.hit->name : "world"};
      return data.collided;
    };
    for (std::size_t i = 0; i < robot.size(); ++i)
      if (robot_checks_world[i] && query(robot[i], links[robot[i].link].name)) return true;
    if (check.check_held_part)
      for (const auto& hs : held)
        if (query(hs, "held_part")) return true;
    return false;
  }
};

CollisionModel::CollisionModel(const Kinematics& kinematics, CollisionOptions options)
    : impl_(std::make_unique<Impl>(kinematics, options)) {
  impl_->buildRobot();
}
CollisionModel::~CollisionModel() = default;
CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel& CollisionModel::operator=(CollisionModel&&) noexcept = default;

void CollisionModel::setScene(const sim::SceneGeometry& scene) {
  impl_->manager.reset();
  impl_->world.clear();
  for (const auto& body : scene.bodies) {
    if (body.kind == sim::BodyKind::kRobot) continue;
    for (const auto& shape : body.shapes) {
      GeometryPtr geometry = makeGeometry(shape, 0.0);
      if (!geometry) continue;
      Impl::WorldShape ws;
      ws.body_id = body.id;
      ws.name = body.name;
      ws.object = std::make_unique<fcl::CollisionObjectd>(geometry, body.X_WB * shape.X_BS);
      ws.object->computeAABB();
      impl_->world.push_back(std::move(ws));
    }
  }
  impl_->manager = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  // User data is set after the vector stops growing, so the pointers stay valid.
  for (auto& ws : impl_->world) {
    ws.object->setUserData(&ws);
    impl_->manager->registerObject(ws.object.get());
  }
  impl_->manager->setup();
}

void CollisionModel::setBasePose(const sim::Pose2& base) {
  impl_->base = base;
  impl_->X_WB = toIsometry(base);
}
sim::Pose2 CollisionModel::basePose() const { return impl_->base; }
Eigen::Isometry3d CollisionModel::X_WB() const { return impl_->X_WB; }

void CollisionModel::attachPart(const std::vector<sim::Shape>& shapes_O,
                                const Eigen::Isometry3d& X_EO, int scene_body_id) {
  detachPart();
  const int tool = impl_->kin.toolLink();
  for (const auto& shape : shapes_O) {
    Impl::RobotShape hs;
    hs.link = tool;
    hs.X_LS = X_EO * shape.X_BS;
    hs.plain = std::make_unique<RobotObject>(shape, 0.0);
    hs.inflated = std::make_unique<RobotObject>(shape, impl_->options.margin_m);
    impl_->held_radius =
        std::max(impl_->held_radius, hs.X_LS.translation().norm() + boundingRadius(shape));
    impl_->held.push_back(std::move(hs));
  }
  // The part touches the gripper; it may hit every link more than one joint from the tool.
  for (std::size_t r = 0; r < impl_->robot.size(); ++r)
    if (!impl_->adjacent(impl_->robot[r].link, tool))
      impl_->held_checks_robot.push_back(static_cast<int>(r));
  impl_->held_body_id = scene_body_id;
}

void CollisionModel::detachPart() {
  impl_->held.clear();
  impl_->held_checks_robot.clear();
  impl_->held_body_id = -1;
  impl_->held_radius = 0.0;
}
bool CollisionModel::holdsPart() const { return !impl_->held.empty(); }

bool CollisionModel::isValid(const ArmConfig& q, const CheckOptions& check) const {
  if (!impl_->kin.withinLimits(q)) return false;
  return !impl_->firstContact(q, check, nullptr);
}

std::optional<Contact> CollisionModel::findContact(const ArmConfig& q,
                                                   const CheckOptions& check) const {
  Contact contact;
  if (impl_->firstContact(q, check, &contact)) return contact;
  return std::nullopt;
}

double CollisionModel::worldClearance(const ArmConfig& q, const CheckOptions& check) const {
  impl_->place(q);
  if (!impl_->manager) return std::numeric_limits<double>::infinity();
  const std::vector<int> ignored = impl_->ignoredFor(check);
  Impl::CallbackData data;
  data.ignored = &ignored;
  for (std::size_t i = 0; i < impl_->robot.size(); ++i)
    if (impl_->robot_checks_world[i])
      impl_->manager->distance(impl_->robot[i].plain.get(), &data, &Impl::distanceCallback);
  if (check.check_held_part)
    for (const auto& hs : impl_->held)
      impl_->manager->distance(hs.plain.get(), &data, &Impl::distanceCallback);
  return data.min_distance;
}

const Kinematics& CollisionModel::kinematics() const { return impl_->kin; }
const CollisionOptions& CollisionModel::options() const { return impl_->options; }
double CollisionModel::heldPartRadius() const { return impl_->held_radius; }
int CollisionModel::selfCollisionPairCount() const {
  return static_cast<int>(impl_->self_pairs.size());
}

}  // namespace evb::planning
