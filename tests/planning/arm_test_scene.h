// A hand-built workstation for the arm tests and the arm benchmark, independent of the scenario
// files: the reference 1.6 x 1.2 m tray (floor top at z = 0.55 m) on its table, two KR500 blocks at
// the table's short ends, four 0.6 x 0.4 m bins at the corners, enclosing walls and a few parts of
// every class on the tray (docs/scenario.md, "The workstation").
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "planning/part_geometry.h"
#include "sim/types.h"

namespace evb::planning::testing {

struct TestPart {
  std::string id;
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  int body_id = -1;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

struct TestBin {
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  sim::Pose2 pose;                                          // footprint centre
  Eigen::Vector3d size_m = Eigen::Vector3d(0.6, 0.4, 0.5);  // outer
  sim::Pose2 place_base_pose;                               // where the robot stands to place
};

struct ArmTestScene {
  sim::SceneGeometry scene;
  std::vector<TestPart> parts;
  std::vector<TestBin> bins;
  double tray_top_z = 0.55;
  Eigen::Vector2d tray_outer_half = Eigen::Vector2d(0.8, 0.6);
  Eigen::Vector2d tray_inner_half = Eigen::Vector2d(0.78, 0.58);
  /// Candidate grasp base poses: base -y side facing the table, 0.10 m from its edge.
  std::vector<sim::Pose2> grasp_base_poses;
  /// LookAtTable: the camera 0.75 m above the tray floor, 0.45 m from the shoulder towards the
  /// table, looking down (found once by camera IK; collision-free at every candidate base pose).
  std::vector<double> look_at_table_rad = {-0.102, 0.106, -0.073, -1.488, 0.008, 1.548, -0.013};

  /// The candidate base pose on the part's side whose shoulder is nearest in x.
  sim::Pose2 nearestBasePose(const Eigen::Vector3d& p_W) const {
    sim::Pose2 best = grasp_base_poses.front();
    double best_d = 1e9;
    for (const auto& b : grasp_base_poses) {
      const bool top = b.y > 0;
      if (top != (p_W.y() > 0)) continue;
      const double shoulder_x = b.x + (top ? 0.363 : -0.363);
      if (std::abs(shoulder_x - p_W.x()) < best_d) {
        best_d = std::abs(shoulder_x - p_W.x());
        best = b;
      }
    }
    return best;
  }
};

inline sim::Shape box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, double yaw = 0) {
  sim::Shape s;
  s.kind = sim::Shape::Kind::kBox;
  s.half_extents_m = 0.5 * size;
  s.X_BS.translation() = center;
  s.X_BS.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return s;
}

inline Eigen::Isometry3d partPose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

/// The base pose on the bottom (y-) or top (y+) long side with its shoulder at x = shoulder_x.
inline sim::Pose2 sideBasePose(bool top, double shoulder_x, double table_half_y = 0.6) {
  const double y = table_half_y + 0.10 + 0.315;
  // Mount offset (0.363, -0.184) in base_link; the base's -y side faces the table.
  return top ? sim::Pose2{shoulder_x - 0.363, y, 0.0} : sim::Pose2{shoulder_x + 0.363, -y, M_PI};
}

inline ArmTestScene makeArmTestScene(const std::map<sim::PartClass, PartGeometry>& geometry,
                                     bool with_parts = true) {
  ArmTestScene s;
  int next_id = 0;
  const auto add = [&](const std::string& name, sim::BodyKind kind, std::vector<sim::Shape> shapes,
                       const Eigen::Isometry3d& X_WB) {
    sim::SceneBody body;
    body.id = next_id++;
    body.name = name;
    body.kind = kind;
    body.shapes = std::move(shapes);
    body.X_WB = X_WB;
    s.scene.bodies.push_back(std::move(body));
    return s.scene.bodies.back().id;
  };
  const double hx = s.tray_outer_half.x(), hy = s.tray_outer_half.y(), top = s.tray_top_z;
  // Table block up to the tray floor, the floor and four 0.05 m walls, 0.02 m thick.
  add("table", sim::BodyKind::kStatic,
      {box({0, 0, (top - 0.01) / 2}, {2 * hx, 2 * hy, top - 0.01}),
       box({0, 0, top - 0.005}, {2 * hx, 2 * hy, 0.01}),
       box({0, hy - 0.01, top + 0.025}, {2 * hx, 0.02, 0.05}),
       box({0, -hy + 0.01, top + 0.025}, {2 * hx, 0.02, 0.05}),
       box({hx - 0.01, 0, top + 0.025}, {0.02, 2 * hy, 0.05}),
       box({-hx + 0.01, 0, top + 0.025}, {0.02, 2 * hy, 0.05})},
      Eigen::Isometry3d::Identity());
  for (int side : {-1, 1})
    add(side < 0 ? "kr500_left" : "kr500_right", sim::BodyKind::kStatic,
        {box({side * (hx + 0.25 + 0.5), 0, 1.0}, {1.0, 1.0, 2.0})}, Eigen::Isometry3d::Identity());
  const sim::PartClass bin_classes[4] = {sim::PartClass::kCoverPlateA, sim::PartClass::kCoverPlateB,
                                         sim::PartClass::kBatteryModule, sim::PartClass::kLBracket};
  for (int k = 0; k < 4; ++k) {
    TestBin bin;
    bin.part_class = bin_classes[k];
    const double sx = (k % 2 == 0) ? -1 : 1, sy = (k < 2) ? 1 : -1;
    bin.pose = {sx * 1.55, sy * 2.05, 0.0};
    // The robot stands beside the bin's inner long side, its -y side facing the bin.
    const double by = bin.pose.y - sy * (0.2 + 0.10 + 0.315);
    bin.place_base_pose =
        sy > 0 ? sim::Pose2{bin.pose.x + 0.363, by, M_PI} : sim::Pose2{bin.pose.x - 0.363, by, 0.0};
    const Eigen::Vector3d z = bin.size_m;
    add("bin_" + std::string(sim::toString(bin.part_class)), sim::BodyKind::kStatic,
        {box({0, 0, 0.01}, {z.x(), z.y(), 0.02}),
         box({0, z.y() / 2 - 0.01, z.z() / 2}, {z.x(), 0.02, z.z()}),
         box({0, -z.y() / 2 + 0.01, z.z() / 2}, {z.x(), 0.02, z.z()}),
         box({z.x() / 2 - 0.01, 0, z.z() / 2}, {0.02, z.y(), z.z()}),
         box({-z.x() / 2 + 0.01, 0, z.z() / 2}, {0.02, z.y(), z.z()})},
        partPose(bin.pose.x, bin.pose.y, 0.0, bin.pose.yaw));
    s.bins.push_back(bin);
  }
  add("walls", sim::BodyKind::kStatic,
      {box({5.05, 0, 1}, {0.1, 8.2, 2}), box({-5.05, 0, 1}, {0.1, 8.2, 2}),
       box({0, 4.05, 1}, {10.2, 0.1, 2}), box({0, -4.05, 1}, {10.2, 0.1, 2})},
      Eigen::Isometry3d::Identity());
  if (with_parts) {
    struct Placement {
      sim::PartClass c;
      double x, y, yaw;
    };
    const std::vector<Placement> placements = {
        {sim::PartClass::kBatteryModule, -0.45, -0.38, 0.0},
        {sim::PartClass::kBatteryModule, -0.08, -0.40, 0.3},
        {sim::PartClass::kBatteryModule, 0.50, -0.35, -0.2},
        {sim::PartClass::kCoverPlateB, 0.22, -0.12, 1.2},
        {sim::PartClass::kLBracket, -0.55, -0.05, 0.5},
        {sim::PartClass::kCoverPlateA, -0.35, 0.30, 0.0},
        {sim::PartClass::kCoverPlateB, 0.30, 0.35, 0.1},
        {sim::PartClass::kLBracket, 0.62, 0.20, 1.4},
    };
    int count[4] = {0, 0, 0, 0};
    for (const auto& p : placements) {
      TestPart part;
      part.part_class = p.c;
      part.id = std::string(sim::toString(p.c)) + "_" + std::to_string(++count[int(p.c)]);
      part.X_WO = partPose(p.x, p.y, top, p.yaw);
      part.body_id = add(part.id, sim::BodyKind::kPart, geometry.at(p.c).shapes_O, part.X_WO);
      s.parts.push_back(part);
    }
  }
  for (bool topside : {false, true})
    for (double x : {-0.5, 0.0, 0.5}) s.grasp_base_poses.push_back(sideBasePose(topside, x, hy));
  s.scene.structure_version = 1;
  return s;
}

}  // namespace evb::planning::testing
