// RgbdCamera lighting: the shaded image follows the Lambert + inverse-square model of its lights
// pixel by pixel, a tilted face is graded where the flat renderer gives it one colour, a shadow
// falls exactly where the segment to the lamp crosses a known box, and depth and ids do not
// depend on the shading.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "sim/sensors.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::sim {
namespace {

using testing::boxShape;

double srgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double linearToSrgb8(double c) {
  c = std::clamp(c, 0.0, 1.0);
  const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return 255.0 * s;
}

// The ray of pixel (u, v) as the camera casts it: origin and direction with z = 1 in C.
struct PixelRay {
  Eigen::Vector3d o, d;
};
PixelRay pixelRay(const CameraIntrinsics& in, const Eigen::Isometry3d& X_WC, double u, double v) {
  return {X_WC.translation(),
          X_WC.linear() * Eigen::Vector3d((u - in.cx) / in.fx, (v - in.cy) / in.fy, 1.0)};
}

// Where a ray meets the plane through q with normal n (t > 0), or nullopt.
std::optional<Eigen::Vector3d> hitPlane(const PixelRay& r, const Eigen::Vector3d& q,
                                        const Eigen::Vector3d& n) {
  const double dn = r.d.dot(n);
  if (std::abs(dn) < 1e-12) return std::nullopt;
  const double t = (q - r.o).dot(n) / dn;
  if (t <= 0) return std::nullopt;
  return r.o + t * r.d;
}

// True if the segment a -> b passes through the axis-aligned box (centre c, half sizes h).
bool segmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& h) {
  const Eigen::Vector3d d = b - a;
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double lo = c[k] - h[k] - a[k], hi = c[k] + h[k] - a[k];
    if (std::abs(d[k]) < 1e-12) {
      if (lo > 0 || hi < 0) return false;
      continue;
    }
    double ta = lo / d[k], tb = hi / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

// Irradiance of a point lamp (intensity I at p_L) on a surface point p with unit normal n.
double lampIrradiance(const Light& lamp, const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  const Eigen::Vector3d l = lamp.position_W - p;
  return lamp.intensity * std::max(0.0, n.dot(l.normalized())) / l.squaredNorm();
}

Eigen::Isometry3d lookingAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() << x, z.cross(x), z;
  X_WC.translation() = eye;
  return X_WC;
}

SensorsOptions withLighting(const Lighting& lighting, bool noise = false) {
  SensorsOptions options = SensorsOptions::kmrIiwaDefaults();
  options.lasers.clear();
  options.camera.noise = noise;
  options.camera.lighting = lighting;
  return options;
}

std::array<int, 3> pixel(const RgbdFrame& f, int u, int v) {
  const std::size_t p = 3 * (static_cast<std::size_t>(v) * f.intrinsics.width + u);
  return {f.rgb[p], f.rgb[p + 1], f.rgb[p + 2]};
}

// A 0.6 x 0.6 m plate tilted 35 deg about x, 1.1 m below a camera looking straight down, and a
// lamp off to the side: the plate's top face is one plane, so only the lights can grade it.
struct TiltedPlate {
  static constexpr double kTilt = 35.0 * std::numbers::pi / 180.0;
  const Eigen::Vector3d centre{0.0, 0.0, 0.5};
  const Eigen::Vector3d half{0.3, 0.3, 0.01};
  const Rgb color{0.8f, 0.7f, 0.6f};
  Eigen::Isometry3d X_WP = Eigen::Translation3d(0.0, 0.0, 0.5) *
                           Eigen::AngleAxisd(kTilt, Eigen::Vector3d::UnitX()) *
                           Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WC = lookingAt({0.0, 0.0, 1.6}, {0.0, 0.001, 0.0});
  SceneGeometry scene() const {
    testing::TestSceneBuilder b;
    b.add("plate", BodyKind::kPart, X_WP).shapes.push_back(boxShape({0, 0, 0}, 2 * half, color));
    return b.build();
  }
  Eigen::Vector3d normal() const { return X_WP.linear() * Eigen::Vector3d::UnitZ(); }
  Eigen::Vector3d topCentre() const { return X_WP * Eigen::Vector3d(0, 0, half.z()); }
  // The top-face point seen at (u, v), if it lies 2 px or more inside the face's edges.
  std::optional<Eigen::Vector3d> topFacePoint(const CameraIntrinsics& in, int u, int v) const {
    for (int du = -2; du <= 2; du += 4) {
      for (int dv = -2; dv <= 2; dv += 4) {
        const auto q = hitPlane(pixelRay(in, X_WC, u + du, v + dv), topCentre(), normal());
        if (!q) return std::nullopt;
        const Eigen::Vector3d q_P = X_WP.inverse() * *q;
        if (std::abs(q_P.x()) > half.x() || std::abs(q_P.y()) > half.y()) return std::nullopt;
      }
    }
    return hitPlane(pixelRay(in, X_WC, u, v), topCentre(), normal());
  }
};

TEST(CameraShadingTest, TiltedFaceIsGradedByThePointLampWhereFlatGivesOneColour) {
  const TiltedPlate plate;
  Lighting shaded;
  shaded.ambient = 0.1;
  shaded.exposure = 1.25;
  Light lamp;
  lamp.position_W = Eigen::Vector3d(0.6, -0.4, 1.4);
  lamp.intensity = 0.9;
  shaded.lights = {lamp};
  Lighting flat = shaded;
  flat.shading = Shading::kFlat;

  Sensors shaded_sensors(withLighting(shaded));
  Sensors flat_sensors(withLighting(flat));
  const SceneGeometry scene = plate.scene();
  shaded_sensors.sync(scene);
  flat_sensors.sync(scene);
  const RgbdFrame s = shaded_sensors.renderRgbd(plate.X_WC, 0.0);
  const RgbdFrame f = flat_sensors.renderRgbd(plate.X_WC, 0.0);

  const CameraIntrinsics& in = s.intrinsics;
  const double albedo[3] = {srgbToLinear(plate.color.r), srgbToLinear(plate.color.g),
                            srgbToLinear(plate.color.b)};
  int face_pixels = 0, worst = 0, lo = 255, hi = 0;
  std::array<int, 3> flat_colour{-1, -1, -1};
  bool flat_uniform = true;
  for (int v = 0; v < in.height; v += 3) {
    for (int u = 0; u < in.width; u += 3) {
      const auto q = plate.topFacePoint(in, u, v);
      if (!q) continue;
      ++face_pixels;
      const double e = shaded.ambient + lampIrradiance(lamp, *q, plate.normal());
      const auto got = pixel(s, u, v);
      for (int c = 0; c < 3; ++c) {
        const int expected = static_cast<int>(std::lround(linearToSrgb8(albedo[c] * e * 1.25)));
        worst = std::max(worst, std::abs(got[c] - expected));
      }
      lo = std::min(lo, got[0]);
      hi = std::max(hi, got[0]);
      const auto fp = pixel(f, u, v);
      if (flat_colour[0] < 0) flat_colour = fp;
      flat_uniform = flat_uniform && fp == flat_colour;
    }
  }
  ASSERT_GT(face_pixels, 3000);
  // Every sampled pixel is the model's colour to within the 8-bit (and 4096-step) rounding.
  EXPECT_LE(worst, 1);
  // Across the face red goes from about 150 (the corner far from the lamp) to about 220.
  EXPECT_GT(hi - lo, 50) << "lo " << lo << " hi " << hi;
  EXPECT_TRUE(flat_uniform) << "the flat renderer gives one plane one colour";
}

TEST(CameraShadingTest, ShadowFallsWhereTheSegmentToTheLampCrossesTheBox) {
  // A white-ish floor at z = 0, a lamp 2 m above it and a 0.2 m box hanging 1 m up in between:
  // the floor points whose segment to the lamp crosses the box get ambient light only.
  const Eigen::Vector3d box_c(0.05, 0.0, 1.0), box_h(0.1, 0.1, 0.1);
  const Rgb floor_color{0.75f, 0.75f, 0.75f};
  testing::TestSceneBuilder b;
  b.add("floor", BodyKind::kStatic, Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, -0.05}, {10, 10, 0.1}, floor_color));
  b.add("box", BodyKind::kObstacle, Eigen::Translation3d(box_c) * Eigen::Isometry3d::Identity())
      .shapes.push_back(boxShape({0, 0, 0}, 2 * box_h, {0.3f, 0.3f, 0.8f}));
  const SceneGeometry scene = b.build();
  Lighting lighting;
  lighting.ambient = 0.2;
  Light lamp;
  lamp.position_W = Eigen::Vector3d(0.0, 0.0, 2.0);
  lamp.intensity = 2.0;
  lamp.shadows = true;
  lighting.lights = {lamp};
  Sensors sensors(withLighting(lighting));
  sensors.sync(scene);
  // Seen from the side and above, so the shadow is not hidden behind the box.
  const Eigen::Isometry3d X_WC = lookingAt({0.0, -1.3, 1.9}, {0.0, 0.0, 0.0});
  RgbdFrame frame;
  std::vector<std::int32_t> ids;
  sensors.renderRgbd(X_WC, 0.0, frame, &ids);
  const CameraIntrinsics& in = frame.intrinsics;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const double albedo = srgbToLinear(floor_color.r);

  // The floor point seen at (u, v) and whether the lamp is blocked there; nullopt if the pixel or
  // a neighbour within 1 px sees something else or lies on the other side of the shadow's edge.
  struct FloorPoint {
    Eigen::Vector3d p;
    bool shadowed;
  };
  const auto floorPoint = [&](int u, int v) -> std::optional<FloorPoint> {
    std::optional<bool> shadowed;
    for (int du = -1; du <= 1; ++du) {
      for (int dv = -1; dv <= 1; ++dv) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= in.width || vv >= in.height) return std::nullopt;
        if (ids[static_cast<std::size_t>(vv) * in.width + uu] != 0) return std::nullopt;
        const auto q = hitPlane(pixelRay(in, X_WC, uu, vv), Eigen::Vector3d::Zero(), up);
        if (!q) return std::nullopt;
        const bool s = segmentHitsBox(*q, lamp.position_W, box_c, box_h);
        if (shadowed && *shadowed != s) return std::nullopt;
        shadowed = s;
      }
    }
    return FloorPoint{*hitPlane(pixelRay(in, X_WC, u, v), Eigen::Vector3d::Zero(), up), *shadowed};
  };

  int lit = 0, dark = 0, worst = 0;
  for (int v = 0; v < in.height; v += 2) {
    for (int u = 0; u < in.width; u += 2) {
      const auto fp = floorPoint(u, v);
      if (!fp) continue;
      (fp->shadowed ? dark : lit)++;
      const double e = lighting.ambient + (fp->shadowed ? 0.0 : lampIrradiance(lamp, fp->p, up));
      const int expected = static_cast<int>(std::lround(linearToSrgb8(albedo * e)));
      worst = std::max(worst, std::abs(pixel(frame, u, v)[0] - expected));
    }
  }
  EXPECT_GT(dark, 2000);
  EXPECT_GT(lit, 20000);
  EXPECT_LE(worst, 1) << "every floor pixel is lit exactly as the lamp and the box say";

  // Along the image row through the shadow's centre: the last shadowed pixel before the edge and
  // the first lit one after it differ by the lamp's share, ambient / (ambient + E_lamp).
  const Eigen::Vector3d shadow_centre = Eigen::Vector3d(box_c.x(), box_c.y(), 0.0) * 2.0;
  const Eigen::Vector3d centre_C = X_WC.inverse() * shadow_centre;
  const int row = static_cast<int>(std::lround(in.cy + in.fy * centre_C.y() / centre_C.z()));
  int u = static_cast<int>(std::lround(in.cx + in.fx * centre_C.x() / centre_C.z()));
  ASSERT_TRUE(floorPoint(u, row) && floorPoint(u, row)->shadowed);
  while (u + 1 < in.width && !(floorPoint(u + 1, row) && !floorPoint(u + 1, row)->shadowed)) ++u;
  while (!floorPoint(u, row)) --u;  // back to the last pixel clear of the edge
  int u_lit = u + 1;
  while (!floorPoint(u_lit, row)) ++u_lit;
  ASSERT_LE(u_lit - u, 4) << "the edge is at most a few pixels wide";
  const FloorPoint in_shadow = *floorPoint(u, row), in_light = *floorPoint(u_lit, row);
  ASSERT_TRUE(in_shadow.shadowed);
  ASSERT_FALSE(in_light.shadowed);
  const double expected_ratio =
      lighting.ambient / (lighting.ambient + lampIrradiance(lamp, in_light.p, up));
  const double measured_ratio = srgbToLinear(pixel(frame, u, row)[0] / 255.0) /
                                srgbToLinear(pixel(frame, u_lit, row)[0] / 255.0);
  EXPECT_NEAR(measured_ratio, expected_ratio, 0.02)
      << "shadowed (" << u << ", " << row << ") against lit (" << u_lit << ", " << row << ")";
  EXPECT_LT(expected_ratio, 0.45);  // the lamp gives more than half of the light there
}

TEST(CameraShadingTest, DepthAndIdsAreTheSameFlatAndShaded) {
  const TiltedPlate plate;
  Lighting flat;
  flat.shading = Shading::kFlat;
  Sensors shaded_sensors(withLighting(Lighting{}, true));
  Sensors flat_sensors(withLighting(flat, true));
  const SceneGeometry scene = plate.scene();
  shaded_sensors.sync(scene);
  flat_sensors.sync(scene);
  RgbdFrame s, f;
  std::vector<std::int32_t> ids_s, ids_f;
  shaded_sensors.renderRgbd(plate.X_WC, 0.0, s, &ids_s);
  flat_sensors.renderRgbd(plate.X_WC, 0.0, f, &ids_f);
  EXPECT_EQ(s.depth_m, f.depth_m);  // noise on, same seed and frame number
  EXPECT_EQ(ids_s, ids_f);
  EXPECT_NE(s.rgb, f.rgb);
}

TEST(CameraShadingTest, ExposureScalesLinearLight) {
  const TiltedPlate plate;
  Lighting one;
  one.exposure = 0.5;
  Lighting two = one;
  two.exposure = 1.0;
  Sensors a(withLighting(one)), c(withLighting(two));
  const SceneGeometry scene = plate.scene();
  a.sync(scene);
  c.sync(scene);
  const RgbdFrame fa = a.renderRgbd(plate.X_WC, 0.0);
  const RgbdFrame fc = c.renderRgbd(plate.X_WC, 0.0);
  const int u = 320, v = 240;
  ASSERT_TRUE(plate.topFacePoint(fa.intrinsics, u, v));
  const double ratio =
      srgbToLinear(pixel(fc, u, v)[1] / 255.0) / srgbToLinear(pixel(fa, u, v)[1] / 255.0);
  EXPECT_NEAR(ratio, 2.0, 0.05);
}

TEST(CameraShadingTest, BadLightingIsRefusedNamingTheField) {
  const auto problem = [](const Lighting& lighting) -> std::string {
    RgbdCameraOptions options;
    options.lighting = lighting;
    try {
      RgbdCamera camera(options);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  Lighting l;
  EXPECT_EQ(problem(l), "");
  l.exposure = 0.0;
  EXPECT_NE(problem(l).find("lighting/exposure"), std::string::npos) << problem(l);
  l = Lighting{};
  l.ambient = -0.1;
  EXPECT_NE(problem(l).find("lighting/ambient"), std::string::npos) << problem(l);
  l = Lighting{};
  l.lights[1].intensity = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(problem(l).find("lighting/lights/1/intensity"), std::string::npos) << problem(l);
  l = Lighting{};
  l.lights[1].shadows = true;  // the lamp casts shadows already
  EXPECT_NE(problem(l).find("lighting/lights/1/shadows"), std::string::npos) << problem(l);
  l = Lighting{};
  l.lights[1].direction_W = Eigen::Vector3d::Zero();
  EXPECT_NE(problem(l).find("lighting/lights/1/direction"), std::string::npos) << problem(l);
  l = Lighting{};
  l.lights[0].position_W.z() = 1e6;
  EXPECT_NE(problem(l).find("lighting/lights/0/position_m"), std::string::npos) << problem(l);
  l = Lighting{};
  l.lights.resize(kMaxLights + 1);
  EXPECT_NE(problem(l).find("lighting/lights: at most"), std::string::npos) << problem(l);
}

}  // namespace
}  // namespace evb::sim
