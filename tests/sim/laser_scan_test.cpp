// LaserScanner through Sensors: ranges to a wall at known geometry, mounting poses, the robot's own
// bodies are invisible, obstacles and parts are seen, no-return and noise conventions.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/sensors.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::sim {
namespace {

using testing::boxShape;
using testing::planarPose;

constexpr double kDeg = std::numbers::pi / 180.0;

SensorsOptions oneLaser(bool noise) {
  SensorsOptions options;
  LaserScannerOptions laser;
  laser.frame = "laser_test";
  laser.noise = noise;
  laser.X_BL = Eigen::Translation3d(0, 0, 0.117) * Eigen::Isometry3d::Identity();
  options.lasers = {laser};
  return options;
}

// A wall whose near face is the plane x = 5 (2 m high, 40 m wide).
SceneGeometry wallScene(testing::TestSceneBuilder& b) {
  b.add("wall", BodyKind::kStatic, Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({5.1, 0, 1.0}, {0.2, 40, 2.0}, {0.8, 0.8, 0.8}));
  return b.build();
}

TEST(LaserScanTest, BeamsHitAWallAtTheRangeOfItsGeometry) {
  testing::TestSceneBuilder b;
  Sensors sensors(oneLaser(false));
  sensors.sync(wallScene(b));
  LaserScan scan;
  sensors.scanLaser(0, Eigen::Isometry3d::Identity(), 2.5, scan);
  ASSERT_EQ(scan.ranges_m.size(), 541u);
  EXPECT_EQ(scan.frame, "laser_test");
  EXPECT_EQ(scan.time_s, 2.5);
  EXPECT_NEAR(scan.angle_min_rad, -135 * kDeg, 1e-12);
  EXPECT_NEAR(scan.angle_increment_rad, 0.5 * kDeg, 1e-12);
  // Beam 270 points along +x of L: straight at the wall.
  EXPECT_NEAR(scan.ranges_m[270], 5.0, 1e-4);
  for (int i = 0; i < 541; ++i) {
    const double angle = scan.angle_min_rad + i * scan.angle_increment_rad;
    if (std::cos(angle) > 0.3) {  // within the 40 m wide wall
      EXPECT_NEAR(scan.ranges_m[i], 5.0 / std::cos(angle), 2e-4 * 5.0 / std::cos(angle)) << i;
    } else if (std::cos(angle) < -0.01) {
      EXPECT_TRUE(std::isinf(scan.ranges_m[i]) && scan.ranges_m[i] > 0) << i;  // no return
    }
  }
}

TEST(LaserScanTest, MountingPoseAndBasePoseComposeAndTruePoseIsReported) {
  testing::TestSceneBuilder b;
  Sensors sensors;  // the KMR's two S300s
  sensors.sync(wallScene(b));
  ASSERT_EQ(sensors.laserCount(), 2u);
  // Base at (1, 0.5) turned +45 deg: laser_front (yaw -45 deg on the base) looks along +x of W.
  const Eigen::Isometry3d X_WB = planarPose(1.0, 0.5, 0.0, 45 * kDeg);
  const std::vector<LaserScan> scans = sensors.scanLasers(X_WB, 0.0);
  const Eigen::Isometry3d X_WL = scans[0].X_WL_true;
  EXPECT_TRUE(X_WL.isApprox(X_WB * scans[0].X_BL, 1e-12));
  EXPECT_NEAR(X_WL.translation().z(), 0.117, 1e-12);
  EXPECT_NEAR(X_WL.linear()(0, 0), 1.0, 1e-9);  // x of L along x of W
  // Noise sigma 0.01 m: within 5 sigma of the true 5 - x_L.
  EXPECT_NEAR(scans[0].ranges_m[270], 5.0 - X_WL.translation().x(), 0.05);
  EXPECT_EQ(scans[1].frame, "laser_rear");
}

TEST(LaserScanTest, RobotBodiesAreInvisibleButObstaclesAndPartsAreSeen) {
  testing::TestSceneBuilder b;
  b.add("wall", BodyKind::kStatic, Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({5.1, 0, 1.0}, {0.2, 40, 2.0}, {0.8, 0.8, 0.8}));
  // The robot's base box encloses the scanner.
  b.add("base_link", BodyKind::kRobot, Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, 0.35}, {1.08, 0.63, 0.7}, {1, 0.6, 0.1}));
  Shape cylinder;
  cylinder.kind = Shape::Kind::kCylinder;
  cylinder.radius_m = 0.3;
  cylinder.length_m = 1.8;
  cylinder.X_BS = Eigen::Translation3d(0, 0, 0.9) * Eigen::Isometry3d::Identity();
  b.add("obstacle_1", BodyKind::kObstacle, planarPose(2.0, 0.0, 0.0, 0.0))
      .shapes.push_back(cylinder);
  b.add("battery_module_1", BodyKind::kPart, planarPose(0.0, 3.0, 0.0, 0.0))
      .shapes.push_back(boxShape({0, 0, 0.1}, {0.303, 0.223, 0.2}, {0.2, 0.6, 0.3}));
  Sensors sensors(oneLaser(false));
  sensors.sync(b.build());
  LaserScan scan;
  sensors.scanLaser(0, Eigen::Isometry3d::Identity(), 0.0, scan);
  EXPECT_NEAR(scan.ranges_m[270], 1.7, 2e-3);           // cylinder front, 32-gon: within 1 mm of r
  EXPECT_NEAR(scan.ranges_m[450], 3.0 - 0.1115, 1e-3);  // beam 450 = +90 deg, the part's face
  // A beam clear of the obstacle still reaches the wall through the robot's own base.
  const int beam = 270 + 60;  // +30 deg
  EXPECT_NEAR(scan.ranges_m[beam], 5.0 / std::cos(30 * kDeg), 1e-3);
  // The camera, unlike the lasers, does see the robot.
  std::vector<std::int32_t> ids;
  RgbdFrame frame;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.translation() = Eigen::Vector3d(0, 0, 1.5);
  X_WC.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  sensors.renderRgbd(X_WC, 0.0, frame, &ids);
  EXPECT_EQ(ids[240 * 640 + 320], 1);
}

TEST(LaserScanTest, RangeNoiseHasSigmaOneCentimetreAndIsSeeded) {
  testing::TestSceneBuilder b;
  const SceneGeometry scene = wallScene(b);
  Sensors a(oneLaser(true)), c(oneLaser(true));
  a.sync(scene);
  c.sync(scene);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int k = 0; k < 40; ++k) {
    LaserScan sa, sc;
    a.scanLaser(0, Eigen::Isometry3d::Identity(), 0.08 * k, sa);
    c.scanLaser(0, Eigen::Isometry3d::Identity(), 0.08 * k, sc);
    EXPECT_EQ(sa.ranges_m, sc.ranges_m);
    for (int i = 190; i <= 350; ++i) {
      const double angle = sa.angle_min_rad + i * sa.angle_increment_rad;
      const double e = sa.ranges_m[i] - 5.0 / std::cos(angle);
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.0007);
}

}  // namespace
}  // namespace evb::sim
