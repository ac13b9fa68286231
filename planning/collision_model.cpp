// CollisionModel on FCL: per-shape collision objects for the robot (plain and margin-inflated), a
// dynamic AABB tree for the world, and an explicit list of self-collision pairs. In front of it,
// isValid's fast path: every robot cylinder covered by a row of spheres, boxes tested exactly
// against boxes, the world's shapes as oriented boxes in a box tree; a pair those tests cannot
// separate (or prove touching) goes to FCL, so the answer is FCL's.
#include "planning/collision_model.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>

#include "planning/collision_primitives.h"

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

// A rigid pose as a plain rotation and translation: fixed-size products of these stay inline,
// where Isometry3d's block expressions did not (the fast path's forward kinematics).
struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Pose operator*(const Pose& o) const {
    Pose out;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        out.R(i, j) = R(i, 0) * o.R(0, j) + R(i, 1) * o.R(1, j) + R(i, 2) * o.R(2, j);
    for (int i = 0; i < 3; ++i)
      out.p[i] = R(i, 0) * o.p[0] + R(i, 1) * o.p[1] + R(i, 2) * o.p[2] + p[i];
    return out;
  }
  // this * (I, t): the same sums as operator* for the translation; the rotation is R itself
  // (what the product with an identity gives, but for the sign of a zero).
  Pose translated(const Eigen::Vector3d& t) const {
    Pose out;
    out.R = R;
    for (int i = 0; i < 3; ++i) out.p[i] = R(i, 0) * t[0] + R(i, 1) * t[1] + R(i, 2) * t[2] + p[i];
    return out;
  }
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R;
    X.translation() = p;
    return X;
  }
  static Pose of(const Eigen::Isometry3d& X) { return {X.linear(), X.translation()}; }
};

// A robot or held shape for the fast tests, in its own frame, plain [0] and inflated [1]: a box
// exactly, a cylinder as its sphere cover (and its bounding box), anything else undecided.
struct FastShape {
  enum class Kind { kBox, kCylinder, kOther };
  Kind kind = Kind::kOther;
  Eigen::Vector3d half[2];  // box: half extents; cylinder: its bounding box's
  CylinderCover cover[2];
  double bound[2] = {std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity()};  // bounding sphere radius

  FastShape() = default;
  FastShape(const sim::Shape& shape, double margin_m) {
    for (int k = 0; k < 2; ++k) {
      const double m = k == 0 ? 0.0 : margin_m;
      if (shape.kind == sim::Shape::Kind::kBox) {
        kind = Kind::kBox;
        half[k] = (shape.half_extents_m.array() + m).matrix();
        bound[k] = half[k].norm();
      } else if (shape.kind == sim::Shape::Kind::kCylinder) {
        kind = Kind::kCylinder;
        const double r = shape.radius_m + m, h = 0.5 * shape.length_m + m;
        half[k] = Eigen::Vector3d(r, r, h);
        cover[k] = coverCylinder(r, h);
        bound[k] = std::hypot(r, h);
      }
    }
  }
  Obb obb(const Pose& X_WS, int k) const { return {X_WS.p, X_WS.R, half[k]}; }
};

enum class Verdict { kSeparated, kTouching, kUndecided };

// Half the extent of a shape's box (axes R, half extents h) or cylinder (axis a, radius r, half
// length h) along the unit direction n: what a separating-axis test compares.
double boxSupport(const Eigen::Matrix3d& R, const Eigen::Vector3d& h, const Eigen::Vector3d& n) {
  return (R.transpose() * n).cwiseAbs().dot(h);
}
double cylinderSupport(const Eigen::Vector3d& a, double r, double h, const Eigen::Vector3d& n) {
  const double c = n.dot(a);
  return h * std::abs(c) + r * std::sqrt(std::max(0.0, 1.0 - c * c));
}

// The closest points of the segments p1 + s d1 and p2 + t d2 (s, t in [-1, 1]).
void closestOnSegments(const Eigen::Vector3d& p1, const Eigen::Vector3d& d1,
                       const Eigen::Vector3d& p2, const Eigen::Vector3d& d2, Eigen::Vector3d& c1,
                       Eigen::Vector3d& c2) {
  const Eigen::Vector3d r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  const double c = d1.dot(r), b = d1.dot(d2), denom = a * e - b * b;
  if (a > 1e-18 && e > 1e-18) {
    s = denom > 1e-12 * a * e ? std::clamp((b * f - c * e) / denom, -1.0, 1.0) : 0.0;
    t = (b * s + f) / e;
    if (t < -1.0 || t > 1.0) {
      t = std::clamp(t, -1.0, 1.0);
      s = std::clamp((t * b - c) / a, -1.0, 1.0);
    }
  }
  c1 = p1 + s * d1;
  c2 = p2 + t * d2;
}

// The box inside a cylinder (its cross-section's inscribed square): touching it proves contact.
Obb inscribedBox(const CylinderCover& cover, const Pose& X_WS) {
  const double s = cover.cylinder_radius * M_SQRT1_2;
  return {X_WS.p, X_WS.R, Eigen::Vector3d(s, s, cover.half_length)};
}

// A cylinder's spheres against a box: separated when no cover sphere reaches it (or a separating
// plane is found); touching when a sphere or the box inside the cylinder touches it and the box
// is exactly the obstacle (box_exact).
Verdict cylinderAgainstBox(const CylinderCover& cover, const Pose& X_WS, const Obb& box,
                           bool box_exact) {
  const Eigen::Vector3d& p = X_WS.p;
  const Eigen::Vector3d axis = X_WS.R.col(2);
  const double r2 = cover.radius * cover.radius;
  bool near = false;
  for (double z : cover.z)
    if (squaredDistanceToObb(p + z * axis, box) <= r2) {
      near = true;
      break;
    }
  if (!near) return Verdict::kSeparated;
  // A separating plane among a few candidate normals: the box's faces, the cylinder's axis, their
  // cross products and the direction between the nearest points.
  const double h = cover.half_length, r = cover.cylinder_radius;
  const Eigen::Vector3d d = box.center - p;
  const auto separates = [&](const Eigen::Vector3d& n_raw) {
    const double len = n_raw.norm();
    if (len < 1e-9) return false;
    const Eigen::Vector3d n = n_raw / len;
    return std::abs(n.dot(d)) > cylinderSupport(axis, r, h, n) + boxSupport(box.R, box.half, n);
  };
  if (separates(axis)) return Verdict::kSeparated;
  for (int i = 0; i < 3; ++i)
    if (separates(box.R.col(i)) || separates(axis.cross(box.R.col(i)))) return Verdict::kSeparated;
  {
    // From the box's point nearest the axis segment's nearest point to the box centre.
    const double t = std::clamp(d.dot(axis), -h, h);
    const Eigen::Vector3d on_axis = p + t * axis;
    const Eigen::Vector3d local = box.R.transpose() * (on_axis - box.center);
    const Eigen::Vector3d nearest =
        box.center + box.R * local.cwiseMax(-box.half).cwiseMin(box.half);
    const Eigen::Vector3d w = on_axis - nearest;
    if (separates(w) || separates(w - w.dot(axis) * axis)) return Verdict::kSeparated;
  }
  if (!box_exact) return Verdict::kUndecided;
  const double inner2 = cover.inner_radius * cover.inner_radius;
  for (double z : cover.inner_z)
    if (squaredDistanceToObb(p + z * axis, box) <= inner2) return Verdict::kTouching;
  if (obbsOverlap(inscribedBox(cover, X_WS), box)) return Verdict::kTouching;
  return Verdict::kUndecided;
}

// Two robot-side shapes (poses X_a, X_b; plain or inflated k_a, k_b).
Verdict fastPair(const FastShape& a, const Pose& X_a, int k_a, const FastShape& b, const Pose& X_b,
                 int k_b) {
  using K = FastShape::Kind;
  const double reach = a.bound[k_a] + b.bound[k_b];
  if ((X_a.p - X_b.p).squaredNorm() > reach * reach) return Verdict::kSeparated;
  if (a.kind == K::kOther || b.kind == K::kOther) return Verdict::kUndecided;
  if (a.kind == K::kBox && b.kind == K::kBox)
    return obbsOverlap(a.obb(X_a, k_a), b.obb(X_b, k_b)) ? Verdict::kTouching : Verdict::kSeparated;
  if (!obbsOverlap(a.obb(X_a, k_a), b.obb(X_b, k_b))) return Verdict::kSeparated;
  if (a.kind == K::kCylinder && b.kind == K::kBox)
    return cylinderAgainstBox(a.cover[k_a], X_a, b.obb(X_b, k_b), true);
  if (a.kind == K::kBox) return fastPair(b, X_b, k_b, a, X_a, k_a);
  // Two cylinders: sphere against sphere, the inner ones for a proof of contact.
  const CylinderCover& ca = a.cover[k_a];
  const CylinderCover& cb = b.cover[k_b];
  const Eigen::Vector3d axis_a = X_a.R.col(2), axis_b = X_b.R.col(2);
  const auto anyPair = [&](const std::vector<double>& za, double ra, const std::vector<double>& zb,
                           double rb) {
    const double r2 = (ra + rb) * (ra + rb);
    for (double z1 : za) {
      const Eigen::Vector3d d = X_a.p + z1 * axis_a - X_b.p;
      for (double z2 : zb)
        if ((d - z2 * axis_b).squaredNorm() <= r2) return true;
    }
    return false;
  };
  if (!anyPair(ca.z, ca.radius, cb.z, cb.radius)) return Verdict::kSeparated;
  {
    const Eigen::Vector3d d = X_b.p - X_a.p;
    const auto separates = [&](const Eigen::Vector3d& n_raw) {
      const double len = n_raw.norm();
      if (len < 1e-9) return false;
      const Eigen::Vector3d n = n_raw / len;
      return std::abs(n.dot(d)) >
             cylinderSupport(axis_a, ca.cylinder_radius, ca.half_length, n) +
                 cylinderSupport(axis_b, cb.cylinder_radius, cb.half_length, n);
    };
    Eigen::Vector3d c1, c2;
    closestOnSegments(X_a.p, ca.half_length * axis_a, X_b.p, cb.half_length * axis_b, c1, c2);
    const Eigen::Vector3d w = c2 - c1;
    if (separates(axis_a) || separates(axis_b) || separates(axis_a.cross(axis_b)) || separates(w) ||
        separates(w - w.dot(axis_a) * axis_a) || separates(w - w.dot(axis_b) * axis_b))
      return Verdict::kSeparated;
  }
  if (anyPair(ca.inner_z, ca.inner_radius, cb.inner_z, cb.inner_radius)) return Verdict::kTouching;
  if (obbsOverlap(inscribedBox(ca, X_a), inscribedBox(cb, X_b))) return Verdict::kTouching;
  return Verdict::kUndecided;
}

// A robot-side shape against a world shape: a box or cylinder as the robot's are tested, anything
// else (a mesh) by the oriented box that holds it, which can only separate.
Verdict fastWorld(const FastShape& a, const Pose& X_a, int k, const FastShape& world,
                  const Pose& X_world, const Obb& world_bound) {
  using K = FastShape::Kind;
  if (world.kind != K::kOther) return fastPair(a, X_a, k, world, X_world, 0);
  if (a.kind == K::kOther) return Verdict::kUndecided;
  if (a.kind == K::kBox)
    return obbsOverlap(a.obb(X_a, k), world_bound) ? Verdict::kUndecided : Verdict::kSeparated;
  return cylinderAgainstBox(a.cover[k], X_a, world_bound, false);
}

// The AABB of a robot-side shape at X_WS (its box, or its cylinder's tight bound).
Aabb aabbOfShape(const FastShape& a, const Pose& X_WS, int k) {
  if (a.kind == FastShape::Kind::kCylinder) {
    const double r = a.half[k].x(), h = a.half[k].z();
    const Eigen::Vector3d axis = X_WS.R.col(2);
    Eigen::Vector3d extent;
    for (int i = 0; i < 3; ++i)
      extent[i] = r * std::sqrt(std::max(0.0, 1.0 - axis[i] * axis[i])) + h * std::abs(axis[i]);
    return {X_WS.p - extent, X_WS.p + extent};
  }
  if (a.kind == FastShape::Kind::kBox) return aabbOf(a.obb(X_WS, k));
  const double inf = std::numeric_limits<double>::infinity();
  return {Eigen::Vector3d::Constant(-inf), Eigen::Vector3d::Constant(inf)};
}

// The oriented box holding a world shape at X_WS.
Obb worldObb(const sim::Shape& shape, const Eigen::Isometry3d& X_WS) {
  Obb box{X_WS.translation(), X_WS.linear(), shape.half_extents_m};
  if (shape.kind == sim::Shape::Kind::kCylinder) {
    box.half = Eigen::Vector3d(shape.radius_m, shape.radius_m, 0.5 * shape.length_m);
  } else if (shape.kind == sim::Shape::Kind::kMesh) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    if (shape.mesh)
      for (const auto& v : shape.mesh->vertices) {
        lo = lo.cwiseMin(v.cast<double>());
        hi = hi.cwiseMax(v.cast<double>());
      }
    if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector3d::Zero();
    box.center = X_WS * (0.5 * (lo + hi));
    box.half = 0.5 * (hi - lo);
  }
  return box;
}

}  // namespace

struct CollisionModel::Impl {
  // One robot (or held-part) shape: plain geometry for self checks, inflated for the world.
  struct RobotShape {
    int link = -1;  // index into kinematics.links(); the tool link for held-part shapes
    Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();
    std::unique_ptr<RobotObject> plain;
    std::unique_ptr<RobotObject> inflated;
    FastShape fast;
    int frame = -1;  // the fast path's moving frame carrying the shape, and its pose there
    Pose X_FS;
    bool X_FS_unrotated = false;  // X_FS.R is exactly the identity: a query only translates
    Pose worldPose(const Pose& X_WF) const {
      return X_FS_unrotated ? X_WF.translated(X_FS.p) : X_WF * X_FS;
    }
    // The fast path's scratch: the pose of this query, and whether the FCL objects have it yet.
    mutable Pose X_WS;
    mutable Aabb aabb;  // for the world checks
    mutable bool placed = false;
    void placeFcl() const {
      if (placed) return;
      const Eigen::Isometry3d X = X_WS.isometry();
      plain->place(X);
      inflated->place(X);
      placed = true;
    }
  };
  struct WorldShape {
    int body_id = -1;
    std::string name;
    std::unique_ptr<fcl::CollisionObjectd> object;
    Obb obb;  // holds the shape
    FastShape fast;
    Pose X;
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
  BoxTree world_tree;                   // over world_aabbs
  std::vector<Aabb> world_aabbs;        // of world[i].obb
  mutable std::vector<int> candidates;  // scratch: world shapes near the robot in this query
  mutable CollisionStats stats;
  sim::Pose2 base;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  mutable std::vector<Eigen::Isometry3d> X_BL;  // scratch
  // The fast path's forward kinematics over the frames that move: the root link and each link
  // with a joint. A link fixed to its parent (flange, gripper, cup, camera) rides in the frame of
  // its nearest moving ancestor, and its shapes are expressed there, so a query composes one pose
  // per joint and one per shape instead of one per URDF link.
  struct MovingFrame {
    int parent = -1;  // index into frames; -1: the base
    int joint = -1;
    Pose X_PF;       // at q = 0, in the parent frame
    int z_sign = 0;  // +1 / -1: the joint turns about +z / -z of the frame; 0: about axis
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  };
  std::vector<MovingFrame> frames;
  std::vector<int> frame_of_link;  // per link
  std::vector<Pose> X_FL;          // per link: its pose in its moving frame
  mutable std::vector<Pose> X_WF;  // scratch, per frame

  void buildFk() {
    const auto& links = kin.links();
    frame_of_link.assign(links.size(), -1);
    X_FL.assign(links.size(), Pose{});
    for (std::size_t l = 0; l < links.size(); ++l) {
      const RobotLink& link = links[l];
      const Pose X_PL = Pose::of(link.X_PL);
      if (link.parent >= 0 && link.joint < 0) {
        frame_of_link[l] = frame_of_link[link.parent];
        X_FL[l] = X_FL[link.parent] * X_PL;
        continue;
      }
      MovingFrame f;
      f.joint = link.joint;
      f.parent = link.parent >= 0 ? frame_of_link[link.parent] : -1;
      f.X_PF = link.parent >= 0 ? X_FL[link.parent] * X_PL : X_PL;
      f.axis = link.axis_L.normalized();
      if ((f.axis - Eigen::Vector3d::UnitZ()).norm() < 1e-12) f.z_sign = 1;
      if ((f.axis + Eigen::Vector3d::UnitZ()).norm() < 1e-12) f.z_sign = -1;
      frame_of_link[l] = static_cast<int>(frames.size());
      frames.push_back(f);
    }
    X_WF.resize(frames.size());
    for (auto& rs : robot) expressInMovingFrame(rs);
  }
  void expressInMovingFrame(RobotShape& rs) const {
    rs.frame = frame_of_link[rs.link];
    rs.X_FS = X_FL[rs.link] * Pose::of(rs.X_LS);
    rs.X_FS_unrotated = rs.X_FS.R == Eigen::Matrix3d::Identity();
  }
  void worldFramePoses(const ArmConfig& q) const {
    const Pose base = Pose::of(X_WB);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const MovingFrame& f = frames[i];
      const Pose& parent = f.parent >= 0 ? X_WF[f.parent] : base;
      Pose& X = X_WF[i];
      X = parent * f.X_PF;
      if (f.joint < 0) continue;
      if (f.z_sign != 0) {
        // The joint's turn about the frame's own z: only its x and y columns change.
        const double a = f.z_sign * q[f.joint];
        const double c = std::cos(a), s = std::sin(a);
        const Eigen::Vector3d x = X.R.col(0), y = X.R.col(1);
        X.R.col(0) = c * x + s * y;
        X.R.col(1) = c * y - s * x;
      } else {
        X.R = X.R * Eigen::AngleAxisd(q[f.joint], f.axis).toRotationMatrix();
      }
    }
  }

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
        rs.fast = FastShape(shape, options.margin_m);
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

  bool isIgnored(int body_id, const CheckOptions& check, bool cup) const {
    if (body_id < 0) return false;
    if (body_id == held_body_id) return true;
    const auto has = [body_id](const std::vector<int>& ids) {
      return std::find(ids.begin(), ids.end(), body_id) != ids.end();
    };
    return has(check.ignored_body_ids) || (cup && has(check.cup_contact_body_ids));
  }

  // FCL on one pair of robot-side shapes (plain geometry), placing them first.
  bool exactPair(const RobotShape& a, const RobotShape& b) const {
    ++stats.exact_pairs;
    a.placeFcl();
    b.placeFcl();
    fcl::CollisionResultd result;
    return fcl::collide(a.plain.get(), b.plain.get(), makeRequest(), result) > 0;
  }

  // isValid's answer without the joint limits: true when something collides. The same as
  // firstContact's, from cheaper tests where they decide.
  bool fastCollides(const ArmConfig& q, const CheckOptions& check) const {
    ++stats.queries;
    worldFramePoses(q);
    for (const auto& rs : robot) {
      rs.X_WS = rs.worldPose(X_WF[rs.frame]);
      rs.placed = false;
    }
    for (const auto& hs : held) {
      hs.X_WS = hs.worldPose(X_WF[hs.frame]);
      hs.placed = false;
    }
    const auto pairCollides = [&](const RobotShape& a, const RobotShape& b) {
      const Verdict v = fastPair(a.fast, a.X_WS, 0, b.fast, b.X_WS, 0);
      if (v == Verdict::kSeparated) return false;
      ++stats.pair_tests;
      return v == Verdict::kTouching || exactPair(a, b);
    };
    if (check.check_self) {
      for (const auto& [a, b] : self_pairs)
        if (pairCollides(robot[a], robot[b])) return true;
      if (check.check_held_part)
        for (const auto& hs : held)
          for (int r : held_checks_robot)
            if (pairCollides(hs, robot[r])) return true;
    }
    if (world_tree.empty()) return false;
    const int k = check.use_margin ? 1 : 0;
    // One walk of the world's tree with the box around every shape to check; each shape then
    // tests only those candidates (none, often, with the arm up in free space).
    Aabb all;
    bool first = true;
    const auto grow = [&](const RobotShape& rs) {
      rs.aabb = aabbOfShape(rs.fast, rs.X_WS, k);
      if (first) all = rs.aabb;
      all.min = all.min.cwiseMin(rs.aabb.min);
      all.max = all.max.cwiseMax(rs.aabb.max);
      first = false;
    };
    for (std::size_t i = 0; i < robot.size(); ++i)
      if (robot_checks_world[i]) grow(robot[i]);
    if (check.check_held_part)
      for (const auto& hs : held) grow(hs);
    candidates.clear();
    world_tree.anyOverlapping(all, [&](int w) {
      candidates.push_back(w);
      return false;
    });
    if (candidates.empty()) return false;
    const auto worldCollides = [&](const RobotShape& rs, bool cup) {
      for (int w : candidates) {
        const WorldShape& ws = world[w];
        if (!rs.aabb.overlaps(world_aabbs[w]) || isIgnored(ws.body_id, check, cup)) continue;
        ++stats.pair_tests;
        const Verdict v = fastWorld(rs.fast, rs.X_WS, k, ws.fast, ws.X, ws.obb);
        if (v == Verdict::kSeparated) continue;
        if (v == Verdict::kTouching) return true;
        ++stats.exact_pairs;
        rs.placeFcl();
        fcl::CollisionResultd result;
        if (fcl::collide(k == 1 ? rs.inflated.get() : rs.plain.get(), ws.object.get(),
                         makeRequest(), result) > 0)
          return true;
      }
      return false;
    };
    for (std::size_t i = 0; i < robot.size(); ++i)
      if (robot_checks_world[i] && worldCollides(robot[i], robot[i].link == cup_link)) return true;
    if (check.check_held_part)
      for (const auto& hs : held)
        if (worldCollides(hs, false)) return true;
    return false;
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
  impl_->buildFk();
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
      ws.obb = worldObb(shape, body.X_WB * shape.X_BS);
      ws.fast = FastShape(shape, 0.0);
      ws.X = Pose::of(body.X_WB * shape.X_BS);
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
  impl_->world_aabbs.clear();
  for (const auto& ws : impl_->world) impl_->world_aabbs.push_back(aabbOf(ws.obb));
  impl_->world_tree.build(impl_->world_aabbs);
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
    hs.fast = FastShape(shape, impl_->options.margin_m);
    impl_->expressInMovingFrame(hs);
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
  if (impl_->options.fast_checks) return !impl_->fastCollides(q, check);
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
const CollisionStats& CollisionModel::stats() const { return impl_->stats; }

}  // namespace evb::planning
