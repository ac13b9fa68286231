// The Embree mirror behind Sensors: static geometry built once, only moved bodies recommitted,
// spawned/removed bodies appear/disappear for camera and lasers, hit ids resolve to body ids.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/embree_scene.h"
#include "sim/sensors.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::sim {
namespace {

using testing::boxShape;
using testing::planarPose;

TEST(SensorsMirrorTest, OnlyMovedBodiesAreRecommittedAndStaticIsBuiltOnce) {
  SceneGeometry scene = testing::workstationScene();
  EmbreeScene mirror;
  mirror.sync(scene);
  const std::uint64_t commits0 = mirror.instanceCommits();
  const std::uint64_t children0 = mirror.childBuilds();
  int moving = 0;
  for (const SceneBody& body : scene.bodies) moving += body.kind != BodyKind::kStatic;
  EXPECT_EQ(mirror.staticBuilds(), 1u);
  EXPECT_EQ(children0, static_cast<std::uint64_t>(moving));
  EXPECT_EQ(commits0, static_cast<std::uint64_t>(moving));
  // Nothing moved: nothing recommitted.
  mirror.sync(scene);
  EXPECT_EQ(mirror.instanceCommits(), commits0);
  // Two bodies moved: two instance commits, no rebuild of any child or the static scene.
  int moved = 0;
  for (SceneBody& body : scene.bodies) {
    if (body.kind != BodyKind::kStatic && moved < 2) {
      body.X_WB.translation().x() += 0.01;
      body.pose_version++;
      ++moved;
    }
  }
  mirror.sync(scene);
  EXPECT_EQ(mirror.instanceCommits(), commits0 + 2);
  EXPECT_EQ(mirror.childBuilds(), children0);
  EXPECT_EQ(mirror.staticBuilds(), 1u);
}

TEST(SensorsMirrorTest, SpawnedObstacleIsSeenAndRemovedObstacleIsGone) {
  testing::TestSceneBuilder b;
  b.add("wall", BodyKind::kStatic, Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({5.1, 0, 1.0}, {0.2, 40, 2.0}, {0.8, 0.8, 0.8}));
  SceneGeometry scene = b.build();
  SensorsOptions options;
  LaserScannerOptions laser;
  laser.noise = false;
  laser.X_BL = Eigen::Translation3d(0, 0, 0.117) * Eigen::Isometry3d::Identity();
  options.lasers = {laser};
  options.camera.noise = false;
  Sensors sensors(options);
  sensors.sync(scene);
  LaserScan scan;
  sensors.scanLaser(0, Eigen::Isometry3d::Identity(), 0.0, scan);
  EXPECT_NEAR(scan.ranges_m[270], 5.0, 1e-4);

  SceneBody obstacle;
  obstacle.id = 42;
  obstacle.name = "obstacle_1";
  obstacle.kind = BodyKind::kObstacle;
  obstacle.X_WB = planarPose(2.0, 0.0, 0.0, 0.0);
  obstacle.pose_version = 1;
  obstacle.shapes.push_back(boxShape({0, 0, 0.9}, {0.5, 0.5, 1.8}, {0.9, 0.1, 0.1}));
  scene.bodies.push_back(obstacle);
  scene.structure_version++;
  sensors.sync(scene);
  sensors.scanLaser(0, Eigen::Isometry3d::Identity(), 0.1, scan);
  EXPECT_NEAR(scan.ranges_m[270], 1.75, 1e-4);
  std::vector<std::int32_t> ids;
  RgbdFrame frame;
  // Camera at laser height looking along +x: the obstacle fills the centre.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.translation() = Eigen::Vector3d(0, 0, 1.0);
  X_WC.linear().col(0) = -Eigen::Vector3d::UnitY();
  X_WC.linear().col(1) = -Eigen::Vector3d::UnitZ();
  X_WC.linear().col(2) = Eigen::Vector3d::UnitX();
  sensors.renderRgbd(X_WC, 0.1, frame, &ids);
  EXPECT_EQ(ids[240 * 640 + 320], 42);
  EXPECT_NEAR(frame.depth_m[240 * 640 + 320], 1.75, 1e-4);

  // The obstacle walks away (pose only), then is removed (structure).
  scene.bodies.back().X_WB = planarPose(2.0, 3.0, 0.0, 0.0);
  scene.bodies.back().pose_version++;
  sensors.sync(scene);
  sensors.scanLaser(0, Eigen::Isometry3d::Identity(), 0.2, scan);
  EXPECT_NEAR(scan.ranges_m[270], 5.0, 1e-4);
  scene.bodies.pop_back();
  scene.structure_version++;
  sensors.sync(scene);
  sensors.renderRgbd(X_WC, 0.3, frame, &ids);
  EXPECT_EQ(ids[240 * 640 + 320], 0);  // the wall again
  EXPECT_NEAR(frame.depth_m[240 * 640 + 320], 5.0, 1e-4);
}

}  // namespace
}  // namespace evb::sim
