// Private: the geometry side of the World's compliant contact. Bodies are unions of boxes and
// cylinders carrying sample points on their edges; a contact is a sample point of one body inside
// a shape of the other, with a depth and a normal. Simbody's own compliant contact covers only
// sphere/ellipsoid/brick-on-half-space and elastic-foundation meshes, which cannot model 3 mm
// plates landing in thin-walled bins; see detail/contact_force.cpp for the force law built on these contacts.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "sim/types.h"

namespace evb::sim::detail {

/// One convex primitive of a collider in its body frame B.
struct ColliderShape {
  enum class Kind { kBox, kCylinder } kind = Kind::kBox;
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  // box half extents; cylinder (r, r, half length)
  int thin_axis = -1;  // box axis thinner than 2 x kThinHalf_m: its normal side comes from the COM
};

/// A collidable body: its shapes and the sample points on their edges, all in B.
struct Collider {
  std::vector<ColliderShape> shapes;
  std::vector<Eigen::Vector3d> points_B;
  Eigen::Vector3d aabb_min_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d aabb_max_B = Eigen::Vector3d::Zero();

  /// Builds the collider from renderable shapes (boxes and cylinders; meshes are ignored).
  static Collider fromShapes(const std::vector<Shape>& shapes, double spacing_m);
  /// Axis-aligned box in W of the collider at X_WB, grown by margin.
  Eigen::AlignedBox3d aabbInWorld(const Eigen::Isometry3d& X_WB, double margin_m) const;
};

/// One contact: point p_W (on body A's surface side), depth > 0 and the unit normal n_W along which
/// the force pushes body A out of body C.
struct ContactPoint {
  Eigen::Vector3d p_W;
  Eigen::Vector3d n_W;
  double depth = 0.0;
};

inline constexpr double kThinHalf_m = 0.005;

/// Appends the contacts between collider A at X_WA (centre of mass com_A_W) and collider C at X_WC.
/// com_rule: a box pushes along the normal of the face its intruder's centre of mass lies beyond
/// (robust against tunnelling through thin plates and walls); without it, or when that centre is
/// inside the box, along the face of least depth. Cylinders always use the least depth.
void findContacts(const Collider& A, const Eigen::Isometry3d& X_WA, const Eigen::Vector3d& com_A_W,
                  const Collider& C, const Eigen::Isometry3d& X_WC, const Eigen::Vector3d& com_C_W,
                  bool com_rule, std::vector<ContactPoint>& out);

}  // namespace evb::sim::detail
