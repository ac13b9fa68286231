// The separating-axis test of two boxes, the sphere cover of a cylinder and the box tree.
#include "planning/collision_primitives.h"

#include <algorithm>
#include <cmath>

namespace evb::planning {

bool obbsOverlap(const Obb& a, const Obb& b) {
  // In a's frame: R maps b's axes, t is b's centre (Gottschalk's OBB-tree test). The small
  // epsilon keeps near-parallel edge axes (cross products close to zero) from separating boxes
  // that overlap.
  constexpr double kEps = 1e-12;
  const Eigen::Matrix3d R = a.R.transpose() * b.R;
  const Eigen::Vector3d t = a.R.transpose() * (b.center - a.center);
  const Eigen::Matrix3d absR = R.cwiseAbs().array() + kEps;
  const Eigen::Vector3d& ha = a.half;
  const Eigen::Vector3d& hb = b.half;
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > ha[i] + absR.row(i).dot(hb)) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > absR.col(j).dot(ha) + hb[j]) return false;
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ha[i1] * absR(i2, j) + ha[i2] * absR(i1, j);
      const double rb = hb[j1] * absR(i, j2) + hb[j2] * absR(i, j1);
      if (std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb) return false;
    }
  }
  return true;
}

CylinderCover coverCylinder(double radius, double half_length, double max_bulge_fraction) {
  // A sphere of radius r centred on the axis holds the cylinder's slice within e = sqrt(r^2 -
  // R^2) of its centre along the axis; n spheres, 2e apart, hold the whole length 2H.
  CylinderCover cover;
  cover.cylinder_radius = radius;
  cover.half_length = half_length;
  const double r = radius * (1.0 + max_bulge_fraction);
  const double e_max = std::sqrt(r * r - radius * radius);
  const int n = std::max(1, static_cast<int>(std::ceil(half_length / e_max - 1e-9)));
  const double e = half_length / n;
  cover.radius = std::sqrt(radius * radius + e * e);
  for (int i = 0; i < n; ++i) cover.z.push_back(-half_length + e * (2 * i + 1));
  // Inside: the largest spheres that fit, from one end face to the other, a radius apart.
  cover.inner_radius = std::min(radius, half_length);
  const double span = half_length - cover.inner_radius;
  const int m = std::max(1, static_cast<int>(std::ceil(2.0 * span / cover.inner_radius)) + 1);
  for (int i = 0; i < m; ++i)
    cover.inner_z.push_back(m == 1 ? 0.0 : -span + 2.0 * span * i / (m - 1));
  return cover;
}

void BoxTree::build(const std::vector<Aabb>& boxes) {
  boxes_ = boxes;
  order_.resize(boxes_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  nodes_.clear();
  if (boxes_.empty()) return;
  nodes_.reserve(2 * boxes_.size());
  buildNode(0, static_cast<int>(boxes_.size()), 0);
}

int BoxTree::buildNode(int begin, int end, int depth) {
  constexpr int kLeafSize = 4;
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Aabb box = boxes_[order_[begin]];
  for (int i = begin + 1; i < end; ++i) {
    box.min = box.min.cwiseMin(boxes_[order_[i]].min);
    box.max = box.max.cwiseMax(boxes_[order_[i]].max);
  }
  nodes_[index].box = box;
  // The stack of anyOverlapping holds at most one entry per level plus one.
  if (end - begin <= kLeafSize || depth >= 30) {
    nodes_[index].first = begin;
    nodes_[index].count = end - begin;
    return index;
  }
  // Split at the median centre along the longest side.
  int axis = 0;
  (box.max - box.min).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int x, int y) {
                     const double cx = boxes_[x].min[axis] + boxes_[x].max[axis];
                     const double cy = boxes_[y].min[axis] + boxes_[y].max[axis];
                     return cx < cy || (cx == cy && x < y);
                   });
  const int left = buildNode(begin, mid, depth + 1);
  const int right = buildNode(mid, end, depth + 1);
  nodes_[index].first = left;
  nodes_[index].right = right;
  return index;
}

}  // namespace evb::planning
