// Sample points on box and cylinder edges, and point-in-shape tests with depth and normal.
#include "sim/detail/contact_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace evb::sim::detail {

namespace {

void sampleSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double spacing,
                   bool include_a, std::vector<Eigen::Vector3d>& out) {
  int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
  n = std::min(n, 64);
  for (int i = include_a ? 0 : 1; i < n; ++i) out.push_back(a + (b - a) * (double(i) / n));
}

// Depth and outward normal (in S) of a point inside a shape; false if outside.
bool insideShape(const ColliderShape& s, const Eigen::Vector3d& p_S,
                 const Eigen::Vector3d& other_com_S, bool com_rule, double& depth,
                 Eigen::Vector3d& n_S) {
  if (s.kind == ColliderShape::Kind::kBox) {
    Eigen::Vector3d d = s.half - p_S.cwiseAbs();
    if (d.minCoeff() <= 0.0) return false;
    int axis;
    if (com_rule) {
      // A face the other body's centre of mass lies beyond: a point that sank deeper than half a
      // thin plate, tray floor or bin wall is still pushed back the way it came, not through. Of
      // those faces, the shallowest: the face the COM lies farthest beyond can be the far end of
      // a long box (two L brackets crossing in a bin), and a push of that depth throws the part.
      double best_depth = std::numeric_limits<double>::infinity();
      int best_axis = -1;
      for (int i = 0; i < 3; ++i) {
        if (std::abs(other_com_S[i]) <= s.half[i]) continue;
        const double side = other_com_S[i] >= 0.0 ? 1.0 : -1.0;
        const double face_depth = s.half[i] - side * p_S[i];
        if (face_depth > 0.0 && face_depth < best_depth) {
          best_depth = face_depth;
          best_axis = i;
        }
      }
      if (best_axis >= 0) {
        depth = best_depth;
        n_S = Eigen::Vector3d::Zero();
        n_S[best_axis] = other_com_S[best_axis] >= 0.0 ? 1.0 : -1.0;
        return true;
      }
      if (s.thin_axis >= 0) {  // the intruder's centre is inside a thin plate: keep its side
        int axis = s.thin_axis;
        double side = other_com_S[axis] >= 0.0 ? 1.0 : -1.0;
        depth = s.half[axis] - side * p_S[axis];
        if (depth <= 0.0) return false;
        n_S = Eigen::Vector3d::Zero();
        n_S[axis] = side;
        return true;
      }
    }
    d.minCoeff(&axis);
    depth = d[axis];
    n_S = Eigen::Vector3d::Zero();
    n_S[axis] = p_S[axis] >= 0.0 ? 1.0 : -1.0;
    return true;
  }
  double r = s.half.x(), hl = s.half.z();
  double rho = std::hypot(p_S.x(), p_S.y());
  double dr = r - rho, dz = hl - std::abs(p_S.z());
  if (dr <= 0.0 || dz <= 0.0) return false;
  if (dz < dr || rho < 1e-9) {
    depth = dz;
    n_S = Eigen::Vector3d(0, 0, p_S.z() >= 0.0 ? 1.0 : -1.0);
  } else {
    depth = dr;
    n_S = Eigen::Vector3d(p_S.x() / rho, p_S.y() / rho, 0.0);
  }
  return true;
}

void pointsInto(const Collider& A, const Eigen::Isometry3d& X_WA, const Collider& C,
                const Eigen::Isometry3d& X_WC, const Eigen::Vector3d& com_A_W, double sign,
                bool com_rule, std::vector<ContactPoint>& out) {
  // Points of A tested against the shapes of C; sign = +1: force on A along the normal out of C.
  Eigen::Isometry3d X_CA = X_WC.inverse() * X_WA;
  Eigen::AlignedBox3d box_C(C.aabb_min_B, C.aabb_max_B);
  for (const ColliderShape& s : C.shapes) {
    Eigen::Isometry3d X_SC = s.X_BS.inverse();
    Eigen::Isometry3d X_SA = X_SC * X_CA;
    Eigen::Vector3d com_S = X_SC * (X_WC.inverse() * com_A_W);
    for (const Eigen::Vector3d& p_A : A.points_B) {
      Eigen::Vector3d p_C = X_CA * p_A;
      if (!box_C.contains(p_C)) continue;
      Eigen::Vector3d p_S = X_SA * p_A;
      double depth;
      Eigen::Vector3d n_S;
      if (!insideShape(s, p_S, com_S, com_rule, depth, n_S)) continue;
      ContactPoint c;
      c.p_W = X_WA * p_A;
      c.n_W = sign * (X_WC.linear() * (s.X_BS.linear() * n_S));
      c.depth = depth;
      out.push_back(c);
    }
  }
}

}  // namespace

Collider Collider::fromShapes(const std::vector<Shape>& shapes, double spacing) {
  Collider c;
  c.aabb_min_B = Eigen::Vector3d::Constant(1e9);
  c.aabb_max_B = Eigen::Vector3d::Constant(-1e9);
  for (const Shape& s : shapes) {
    ColliderShape cs;
    cs.X_BS = s.X_BS;
    std::vector<Eigen::Vector3d> local;
    if (s.kind == Shape::Kind::kBox) {
      cs.kind = ColliderShape::Kind::kBox;
      cs.half = s.half_extents_m;
      int thin;
      if (cs.half.minCoeff(&thin) < kThinHalf_m) cs.thin_axis = thin;
      // Sample points sit 0.2 mm inside the faces, so two parts with identical
      // footprints (stacked by the same release pose) still see each other's points inside.
      Eigen::Vector3d h;
      for (int i = 0; i < 3; ++i) h[i] = cs.half[i] - std::min(0.0002, 0.25 * cs.half[i]);
      for (int axis = 0; axis < 3; ++axis) {
        int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        for (int s1 : {-1, 1}) {
          for (int s2 : {-1, 1}) {
            Eigen::Vector3d a, b;
            a[axis] = -h[axis];
            b[axis] = h[axis];
            a[a1] = b[a1] = s1 * h[a1];
            a[a2] = b[a2] = s2 * h[a2];
            // Corners once: include the start only for edges along x.
            sampleSegment(a, b, spacing, axis == 0, local);
            if (axis == 0) local.push_back(b);
          }
        }
      }
    } else if (s.kind == Shape::Kind::kCylinder) {
      cs.kind = ColliderShape::Kind::kCylinder;
      cs.half = Eigen::Vector3d(s.radius_m, s.radius_m, 0.5 * s.length_m);
      int n = std::clamp(static_cast<int>(std::ceil(2 * M_PI * s.radius_m / spacing)), 8, 48);
      for (double z : {-0.5 * s.length_m, 0.5 * s.length_m}) {
        for (int i = 0; i < n; ++i) {
          double a = 2 * M_PI * i / n;
          local.emplace_back(s.radius_m * std::cos(a), s.radius_m * std::sin(a), z);
          local.emplace_back(0.5 * s.radius_m * std::cos(a), 0.5 * s.radius_m * std::sin(a), z);
        }
        local.emplace_back(0, 0, z);
      }
    } else {
      continue;
    }
    for (const Eigen::Vector3d& p : local) c.points_B.push_back(s.X_BS * p);
    // The bounds cover the full shape (the points are inset).
    for (int corner = 0; corner < 8; ++corner) {
      Eigen::Vector3d p((corner & 1) ? cs.half.x() : -cs.half.x(),
                        (corner & 2) ? cs.half.y() : -cs.half.y(),
                        (corner & 4) ? cs.half.z() : -cs.half.z());
      Eigen::Vector3d p_B = s.X_BS * p;
      c.aabb_min_B = c.aabb_min_B.cwiseMin(p_B);
      c.aabb_max_B = c.aabb_max_B.cwiseMax(p_B);
    }
    c.shapes.push_back(cs);
  }
  return c;
}

Eigen::AlignedBox3d Collider::aabbInWorld(const Eigen::Isometry3d& X_WB, double margin) const {
  Eigen::AlignedBox3d out;
  Eigen::AlignedBox3d local(aabb_min_B, aabb_max_B);
  for (int i = 0; i < 8; ++i) {
    out.extend(X_WB * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
  }
  out.min().array() -= margin;
  out.max().array() += margin;
  return out;
}

void findContacts(const Collider& A, const Eigen::Isometry3d& X_WA, const Eigen::Vector3d& com_A_W,
                  const Collider& C, const Eigen::Isometry3d& X_WC, const Eigen::Vector3d& com_C_W,
                  bool com_rule, std::vector<ContactPoint>& out) {
  pointsInto(A, X_WA, C, X_WC, com_A_W, +1.0, com_rule, out);
  pointsInto(C, X_WC, A, X_WA, com_C_W, -1.0, com_rule, out);
}

}  // namespace evb::sim::detail
