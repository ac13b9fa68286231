// RgbdCamera: a box at a known pose lands on the right pixels at the right depths (analytic ray/box
// intersection), moving bodies follow their poses, noise follows its model, ids and colours.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "sim/sensors.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::sim {
namespace {

using testing::boxShape;
using testing::planarPose;

// Distance along a ray (unit-z direction in C, so t = depth) to an oriented box; +inf if missed.
double rayBoxDepth(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                   const Eigen::Isometry3d& X_WBox, const Eigen::Vector3d& half) {
  const Eigen::Isometry3d X_BoxW = X_WBox.inverse();
  const Eigen::Vector3d ob = X_BoxW * o;
  const Eigen::Vector3d db = X_BoxW.linear() * d;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(db[a]) < 1e-12) {
      if (std::abs(ob[a]) > half[a]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double ta = (-half[a] - ob[a]) / db[a], tb = (half[a] - ob[a]) / db[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

// Checks every pixel of `frame` against the analytic box; pixels whose 1-px neighbourhood crosses
// the silhouette are skipped (the 1 px tolerance). Returns the number of pixels checked as hits.
int expectBoxImage(const RgbdFrame& frame, const std::vector<std::int32_t>& ids, int box_id,
                   const Eigen::Isometry3d& X_WBox, const Eigen::Vector3d& half) {
  const CameraIntrinsics& in = frame.intrinsics;
  const Eigen::Isometry3d& X_WC = frame.X_WC_true;
  auto depthAt = [&](double u, double v) {
    const Eigen::Vector3d d_C((u - in.cx) / in.fx, (v - in.cy) / in.fy, 1.0);
    return rayBoxDepth(X_WC.translation(), X_WC.linear() * d_C, X_WBox, half);
  };
  int hits = 0, mismatches = 0;
  for (int v = 0; v < in.height; ++v) {
    for (int u = 0; u < in.width; ++u) {
      const double z = depthAt(u, v);
      bool near_edge = false;
      for (int dv = -1; dv <= 1 && !near_edge; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          if (std::isinf(depthAt(u + du, v + dv)) != std::isinf(z)) near_edge = true;
        }
      }
      if (near_edge) continue;
      const std::size_t p = static_cast<std::size_t>(v) * in.width + u;
      if (std::isinf(z)) {
        if (ids[p] == box_id) ++mismatches;
      } else {
        ++hits;
        if (ids[p] != box_id || std::abs(frame.depth_m[p] - z) > 0.002) {
          if (mismatches++ < 5) {
            ADD_FAILURE() << "pixel (" << u << ", " << v << "): id " << ids[p] << " depth "
                          << frame.depth_m[p] << ", expected box at " << z;
          }
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
  return hits;
}

SensorsOptions noiseless() {
  SensorsOptions options = SensorsOptions::kmrIiwaDefaults();
  options.camera.noise = false;
  return options;
}

TEST(CameraRenderTest, StaticBoxAppearsAtAnalyticPixelsAndDepths) {
  testing::TestSceneBuilder b;
  const Eigen::Isometry3d X_WBox = planarPose(0.1, -0.05, 2.0, 0.3);
  const Eigen::Vector3d half(0.2, 0.1, 0.05);
  const int id = b.add("box", BodyKind::kStatic, X_WBox)
                             .shapes.emplace_back(boxShape({0, 0, 0}, 2 * half, {0.8, 0.2, 0.2}))
                             .kind == Shape::Kind::kBox
                     ? 0
                     : -1;
  Sensors sensors(noiseless());
  sensors.sync(b.build());
  RgbdFrame frame;
  std::vector<std::int32_t> ids;
  sensors.renderRgbd(Eigen::Isometry3d::Identity(), 1.5, frame, &ids);
  EXPECT_EQ(frame.time_s, 1.5);
  EXPECT_EQ(frame.rgb.size(), 640u * 480u * 3u);
  // Front face z = 1.95: u from 320 + 614 * x / 1.95 over the rotated footprint; > 5000 pixels.
  EXPECT_GT(expectBoxImage(frame, ids, id, X_WBox, half), 5000);
  // The centre pixel sees the front face at 1.95 m exactly (noise off).
  EXPECT_NEAR(frame.depth_m[240 * 640 + 320], 1.95, 1e-4);
  EXPECT_EQ(frame.depth_m[0], 0.f);  // nothing there
}

TEST(CameraRenderTest, MovingPartFollowsItsPoseFromAnObliqueCamera) {
  testing::TestSceneBuilder b;
  const Eigen::Vector3d half(0.15, 0.11, 0.0175);
  Eigen::Isometry3d X_WO = planarPose(0.3, 0.2, 0.55, 0.4);
  b.add("battery_module_1", BodyKind::kPart, X_WO)
      .shapes.push_back(boxShape({0, 0, half.z()}, 2 * half, {0.2, 0.62, 0.3}));
  SceneGeometry scene = b.build();
  Sensors sensors(noiseless());
  sensors.sync(scene);
  // Camera 0.7 m above and beside the part, tilted: x right, y down, z forward.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.translation() = Eigen::Vector3d(0.2, -0.1, 1.3);
  X_WC.linear() = (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()))
                      .toRotationMatrix();
  RgbdFrame frame;
  std::vector<std::int32_t> ids;
  sensors.renderRgbd(X_WC, 0.0, frame, &ids);
  const Eigen::Isometry3d X_WBox = X_WO * Eigen::Translation3d(0, 0, half.z());
  EXPECT_GT(expectBoxImage(frame, ids, 0, X_WBox, half), 3000);

  // Move the part: only its instance is recommitted and the image follows.
  X_WO = planarPose(0.1, 0.35, 0.55, -0.7);
  scene.bodies[0].X_WB = X_WO;
  scene.bodies[0].pose_version++;
  sensors.sync(scene);
  sensors.renderRgbd(X_WC, 0.1, frame, &ids);
  EXPECT_GT(expectBoxImage(frame, ids, 0, X_WO * Eigen::Translation3d(0, 0, half.z()), half), 3000);
}

TEST(CameraRenderTest, DepthNoiseHasTheModelledSpreadAndIsSeeded) {
  testing::TestSceneBuilder b;
  b.add("wall", BodyKind::kStatic, Eigen::Translation3d(0, 0, 3.05) * Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, 0}, {20, 20, 0.1}, {0.5, 0.5, 0.5}));
  const SceneGeometry scene = b.build();
  SensorsOptions options = SensorsOptions::kmrIiwaDefaults();
  options.seed = 7;
  Sensors a(options), c(options);
  a.sync(scene);
  c.sync(scene);
  const RgbdFrame fa = a.renderRgbd(Eigen::Isometry3d::Identity(), 0.0);
  const RgbdFrame fc = c.renderRgbd(Eigen::Isometry3d::Identity(), 0.0);
  EXPECT_EQ(fa.depth_m, fc.depth_m);  // same seed, same frame number
  double sum = 0, sum2 = 0;
  for (float z : fa.depth_m) {
    const double e = z - 3.0;
    sum += e;
    sum2 += e * e;
  }
  const double n = static_cast<double>(fa.depth_m.size());
  const double sigma_expected = 0.001 * 3.0 * 3.0;
  EXPECT_NEAR(sum / n, 0.0, 0.0005);
  EXPECT_NEAR(std::sqrt(sum2 / n), sigma_expected, 0.05 * sigma_expected);
  const RgbdFrame second = a.renderRgbd(Eigen::Isometry3d::Identity(), 0.1);
  EXPECT_NE(second.depth_m, fa.depth_m);  // a new frame gets new noise
}

TEST(CameraRenderTest, DepthOutsideValidRangeIsZeroAndRgbStillShowsIt) {
  testing::TestSceneBuilder b;
  b.add("near", BodyKind::kObstacle,
        Eigen::Translation3d(0, 0, 0.15) * Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, 0}, {0.1, 0.1, 0.02}, {1.0, 0.0, 0.0}));
  b.add("far", BodyKind::kStatic, Eigen::Translation3d(0, 0, 12.0) * Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, 0}, {40, 40, 0.1}, {0.0, 0.0, 1.0}));
  Sensors sensors(noiseless());
  sensors.sync(b.build());
  RgbdFrame frame;
  std::vector<std::int32_t> ids;
  sensors.renderRgbd(Eigen::Isometry3d::Identity(), 0.0, frame, &ids);
  const std::size_t centre = 240 * 640 + 320;
  EXPECT_EQ(ids[centre], 0);
  EXPECT_EQ(frame.depth_m[centre], 0.f);  // 0.14 m < 0.2 m
  EXPECT_GT(frame.rgb[3 * centre], 100);  // red, shaded
  EXPECT_EQ(frame.rgb[3 * centre + 2], 0);
  EXPECT_EQ(ids[0], 1);
  EXPECT_EQ(frame.depth_m[0], 0.f);  // 11.95 m > 10 m
}

TEST(CameraRenderTest, LambertShadingDarkensFacesTurnedFromTheLight) {
  testing::TestSceneBuilder b;
  b.add("floor", BodyKind::kStatic, Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, -0.05}, {10, 10, 0.1}, {0.5, 0.5, 0.5}));
  Sensors sensors(noiseless());
  sensors.sync(b.build());
  Eigen::Isometry3d down = Eigen::Isometry3d::Identity();
  down.translation() = Eigen::Vector3d(0, 0, 1.0);
  down.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const RgbdFrame lit = sensors.renderRgbd(down, 0.0);
  // The same grey seen lit from above is brighter than the ambient-only floor seen from below.
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Eigen::Vector3d(0, 0, -1.0);
  const RgbdFrame unlit = sensors.renderRgbd(up, 0.0);
  const std::size_t centre = 3 * (240 * 640 + 320);
  EXPECT_GT(lit.rgb[centre], unlit.rgb[centre] + 40);
  EXPECT_NEAR(lit.depth_m[centre / 3], 1.0, 1e-4);
}

}  // namespace
}  // namespace evb::sim
