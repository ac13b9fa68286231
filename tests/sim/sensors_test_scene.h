// A hand-built SceneGeometry of the reference workstation (docs/scenario.md, "The workstation")
// for the sensor tests and the sensors benchmark: floor, walls, table + 1.6 x 1.2 m tray, two
// KR500 blocks, four bins, parts on the tray and a simplified robot. Independent of sim::World on
// purpose.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::sim::testing {

/// The layout figures the tests check the occupancy map against.
struct TestLayout {
  double table_half_x = 0.8, table_half_y = 0.6, table_top_z = 0.54;
  double kr500_center_x = 1.55, kr500_half = 0.5, kr500_height = 2.0;
  double bin_center_x = 1.6, bin_center_y = 1.9;  // one bin per quadrant (+-x, +-y)
  double bin_half_x = 0.3, bin_half_y = 0.2, bin_height = 0.5, bin_wall = 0.02;
  double wall_x = 4.5, wall_y = 3.5, wall_thickness = 0.1, wall_height = 2.0;
};

inline Shape boxShape(const Eigen::Vector3d& center, const Eigen::Vector3d& size, Rgb color) {
  Shape shape;
  shape.kind = Shape::Kind::kBox;
  shape.half_extents_m = 0.5 * size;
  shape.X_BS = Eigen::Translation3d(center) * Eigen::Isometry3d::Identity();
  shape.color = color;
  return shape;
}

inline Eigen::Isometry3d planarPose(double x, double y, double z, double yaw) {
  return Eigen::Translation3d(x, y, z) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
         Eigen::Isometry3d::Identity();
}

class TestSceneBuilder {
 public:
  SceneBody& add(std::string name, BodyKind kind, const Eigen::Isometry3d& X_WB) {
    SceneBody body;
    body.id = next_id_++;
    body.name = std::move(name);
    body.kind = kind;
    body.X_WB = X_WB;
    body.pose_version = 1;
    scene_.bodies.push_back(std::move(body));
    return scene_.bodies.back();
  }
  SceneGeometry build() {
    scene_.structure_version = 1;
    return scene_;
  }

 private:
  SceneGeometry scene_;
  int next_id_ = 0;
};

/// The static workstation, parts on the tray and (optionally) a robot base + arm column at `base`.
inline SceneGeometry workstationScene(const TestLayout& L = {}, bool with_robot = true,
                                      const Eigen::Isometry3d& X_WB_robot = planarPose(0.0, -1.025,
                                                                                       0.0, 0.0)) {
  TestSceneBuilder b;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  b.add("floor", BodyKind::kStatic, I)
      .shapes.push_back(
          boxShape({0, 0, -0.01}, {2 * L.wall_x + 1, 2 * L.wall_y + 1, 0.02}, {0.45, 0.45, 0.42}));
  SceneBody& walls = b.add("walls", BodyKind::kStatic, I);
  const Rgb wall_color{0.85, 0.85, 0.8};
  const double t = L.wall_thickness, h = L.wall_height;
  walls.shapes.push_back(
      boxShape({L.wall_x + t / 2, 0, h / 2}, {t, 2 * L.wall_y + 2 * t, h}, wall_color));
  walls.shapes.push_back(
      boxShape({-L.wall_x - t / 2, 0, h / 2}, {t, 2 * L.wall_y + 2 * t, h}, wall_color));
  walls.shapes.push_back(boxShape({0, L.wall_y + t / 2, h / 2}, {2 * L.wall_x, t, h}, wall_color));
  walls.shapes.push_back(boxShape({0, -L.wall_y - t / 2, h / 2}, {2 * L.wall_x, t, h}, wall_color));
  b.add("table", BodyKind::kStatic, I)
      .shapes.push_back(boxShape({0, 0, L.table_top_z / 2},
                                 {2 * L.table_half_x, 2 * L.table_half_y, L.table_top_z},
                                 {0.35, 0.33, 0.3}));
  SceneBody& tray = b.add("tray", BodyKind::kStatic, I);
  const Rgb tray_color{0.15, 0.15, 0.18};
  const double tx = L.table_half_x, ty = L.table_half_y, z0 = L.table_top_z;
  tray.shapes.push_back(boxShape({0, 0, z0 + 0.005}, {2 * tx, 2 * ty, 0.01}, tray_color));
  tray.shapes.push_back(boxShape({tx - 0.01, 0, z0 + 0.035}, {0.02, 2 * ty, 0.05}, tray_color));
  tray.shapes.push_back(boxShape({-tx + 0.01, 0, z0 + 0.035}, {0.02, 2 * ty, 0.05}, tray_color));
  tray.shapes.push_back(
      boxShape({0, ty - 0.01, z0 + 0.035}, {2 * tx - 0.04, 0.02, 0.05}, tray_color));
  tray.shapes.push_back(
      boxShape({0, -ty + 0.01, z0 + 0.035}, {2 * tx - 0.04, 0.02, 0.05}, tray_color));
  for (int side : {-1, 1}) {
    b.add(side > 0 ? "kr500_east" : "kr500_west", BodyKind::kStatic, I)
        .shapes.push_back(boxShape({side * L.kr500_center_x, 0, L.kr500_height / 2},
                                   {2 * L.kr500_half, 2 * L.kr500_half, L.kr500_height},
                                   {0.95, 0.55, 0.1}));
  }
  int bin_index = 0;
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      SceneBody& bin = b.add("bin_" + std::to_string(bin_index++), BodyKind::kStatic,
                             planarPose(sx * L.bin_center_x, sy * L.bin_center_y, 0.0, 0.0));
      const Rgb c{0.3f + 0.15f * bin_index, 0.3, 0.6};
      const double bx = L.bin_half_x, by = L.bin_half_y, bh = L.bin_height, w = L.bin_wall;
      bin.shapes.push_back(boxShape({0, 0, w / 2}, {2 * bx, 2 * by, w}, c));
      bin.shapes.push_back(boxShape({bx - w / 2, 0, bh / 2}, {w, 2 * by, bh}, c));
      bin.shapes.push_back(boxShape({-bx + w / 2, 0, bh / 2}, {w, 2 * by, bh}, c));
      bin.shapes.push_back(boxShape({0, by - w / 2, bh / 2}, {2 * bx - 2 * w, w, bh}, c));
      bin.shapes.push_back(boxShape({0, -by + w / 2, bh / 2}, {2 * bx - 2 * w, w, bh}, c));
    }
  }
  // Parts on the tray floor (z = 0.55): modules, plates and brackets, some rotated in the plane.
  const double floor_z = z0 + 0.01;
  int n = 0;
  for (int i = 0; i < 8; ++i) {
    SceneBody& part =
        b.add("battery_module_" + std::to_string(i + 1), BodyKind::kPart,
              planarPose(-0.6 + 0.17 * i, (i % 2 ? 0.3 : -0.3), floor_z, 0.1 * (i % 3)));
    part.shapes.push_back(boxShape({0, 0, 0.0175}, {0.303 * 0.5, 0.223, 0.035}, {0.2, 0.62, 0.3}));
    ++n;
  }
  for (int i = 0; i < 5; ++i) {
    SceneBody& part = b.add("cover_plate_a_" + std::to_string(i + 1), BodyKind::kPart,
                            planarPose(-0.5 + 0.25 * i, 0.0, floor_z, 0.0));
    part.shapes.push_back(boxShape({0, 0, 0.0015}, {0.2, 0.15, 0.003}, {0.8, 0.82, 0.86}));
  }
  for (int i = 0; i < 7; ++i) {
    SceneBody& part = b.add("l_bracket_" + std::to_string(i + 1), BodyKind::kPart,
                            planarPose(-0.6 + 0.2 * i, 0.5, floor_z, 0.3));
    part.shapes.push_back(boxShape({0, 0, 0.002}, {0.15, 0.06, 0.004}, {0.75, 0.2, 0.2}));
    part.shapes.push_back(boxShape({0, -0.028, 0.032}, {0.15, 0.004, 0.056}, {0.75, 0.2, 0.2}));
  }
  if (with_robot) {
    SceneBody& base = b.add("base_link", BodyKind::kRobot, X_WB_robot);
    base.shapes.push_back(boxShape({0, 0, 0.35}, {1.08, 0.63, 0.7}, {0.95, 0.6, 0.1}));
    SceneBody& link =
        b.add("iiwa_link_1", BodyKind::kRobot, X_WB_robot * planarPose(0.363, -0.184, 0.7, 0.0));
    Shape column;
    column.kind = Shape::Kind::kCylinder;
    column.radius_m = 0.08;
    column.length_m = 0.36;
    column.X_BS = Eigen::Translation3d(0, 0, 0.18) * Eigen::Isometry3d::Identity();
    column.color = {0.9, 0.45, 0.1};
    link.shapes.push_back(column);
  }
  return b.build();
}

/// A camera pose over the near (-y) half of the tray, like the LookAtTable view: 0.65 m above the
/// tray floor, looking down and slightly towards +y.
inline Eigen::Isometry3d lookAtTablePose() {
  const Eigen::Vector3d p_WC(0.0, -0.55, 1.25);
  const Eigen::Vector3d target(0.0, -0.1, 0.55);
  const Eigen::Vector3d z = (target - p_WC).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();  // image right = +x of W
  const Eigen::Vector3d y = z.cross(x).normalized();
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear().col(0) = y.cross(z);
  X_WC.linear().col(1) = y;
  X_WC.linear().col(2) = z;
  X_WC.translation() = p_WC;
  return X_WC;
}

}  // namespace evb::sim::testing
