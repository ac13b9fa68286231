// Cheap geometric tests for the arm's collision model: oriented boxes, spheres covering a
// cylinder, and a bounding-volume tree over the world's boxes. The tests are conservative where
// they are not exact, so that "separated" is always true and anything else can go to FCL.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace evb::planning {

/// An oriented box in W: centre, axes (columns of R) and half extents along them.
struct Obb {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

/// An axis-aligned box in W.
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  bool overlaps(const Aabb& o) const {
    return (min.array() <= o.max.array()).all() && (o.min.array() <= max.array()).all();
  }
};

/// The tightest AABB of an oriented box.
inline Aabb aabbOf(const Obb& box) {
  const Eigen::Vector3d extent = box.R.cwiseAbs() * box.half;
  return {box.center - extent, box.center + extent};
}

/// True if the two boxes share a point (separating-axis test on the 15 axes); touching counts.
bool obbsOverlap(const Obb& a, const Obb& b);

/// Squared distance from p to the box (0 inside it).
inline double squaredDistanceToObb(const Eigen::Vector3d& p, const Obb& box) {
  const Eigen::Vector3d local = box.R.transpose() * (p - box.center);
  const Eigen::Vector3d outside = (local.cwiseAbs() - box.half).cwiseMax(0.0);
  return outside.squaredNorm();
}

/// Sphere centres on the axis of a cylinder (axis z, centred on its origin) and one radius, such
/// that the union of the spheres holds the whole cylinder. The spheres stick out of the cylinder
/// by at most max_bulge_fraction of its radius sideways (more over the end faces' centres).
struct CylinderCover {
  std::vector<double> z;  // centres on the axis, in the cylinder's frame
  double radius = 0.0;
  // Spheres inside the cylinder, for the opposite proof: whatever one of them touches, the
  // cylinder touches.
  std::vector<double> inner_z;
  double inner_radius = 0.0;
  double cylinder_radius = 0.0;  // the cylinder covered
  double half_length = 0.0;
};
CylinderCover coverCylinder(double radius, double half_length, double max_bulge_fraction = 0.05);

/// A static bounding-volume tree over boxes' AABBs (median splits, a few boxes per leaf): which
/// boxes may touch a query box, in a fixed order (deterministic).
class BoxTree {
 public:
  void build(const std::vector<Aabb>& boxes);
  bool empty() const { return nodes_.empty(); }
  /// Calls visit(index) for every box whose AABB overlaps `query`, until visit returns true;
  /// returns true then.
  template <typename Visit>
  bool anyOverlapping(const Aabb& query, Visit&& visit) const {
    if (nodes_.empty()) return false;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (!node.box.overlaps(query)) continue;
      if (node.count > 0) {
        for (int i = node.first; i < node.first + node.count; ++i)
          if (boxes_[order_[i]].overlaps(query) && visit(order_[i])) return true;
        continue;
      }
      stack[top++] = node.right;
      stack[top++] = node.first;  // left child: visited first
    }
    return false;
  }

 private:
  struct Node {
    Aabb box;
    int first = 0;  // leaf: first index into order_; inner node: left child
    int count = 0;  // leaf: number of boxes; 0 for an inner node
    int right = 0;
  };
  int buildNode(int begin, int end, int depth);

  std::vector<Aabb> boxes_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

}  // namespace evb::planning
