// How the simulated camera lights the scene: shading mode, exposure, ambient term and the
// workshop's lights. Plain data, read from a scenario's `lighting` object and used by the camera.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace evb::sim {

/// One light of the workshop. Irradiance is relative to the surface colour: a white surface that
/// receives irradiance 1 is full white at exposure 1.
/// - kPoint: a lamp at position_W; a surface at distance d whose normal makes angle theta with the
///   direction to the lamp receives intensity * cos(theta) / d^2.
/// - kDirectional: parallel light travelling along direction_W (a skylight, a far bank of lamps);
///   a surface facing it at angle theta receives intensity * cos(theta).
/// With `shadows`, a second ray per lit pixel checks that nothing blocks the way to the light.
struct Light {
  enum class Kind { kPoint, kDirectional };
  Kind kind = Kind::kPoint;
  Eigen::Vector3d position_W = Eigen::Vector3d(0.0, 0.0, 3.0);    // kPoint
  Eigen::Vector3d direction_W = Eigen::Vector3d(0.0, 0.0, -1.0);  // kDirectional, any length > 0
  double intensity = 1.0;
  bool shadows = false;
};

/// kShaded: per-pixel Lambertian shading from `lights` plus `ambient`, scaled by `exposure`, with
/// hard shadows from the light that has `shadows`. kFlat: the simpler renderer kept for
/// comparison: one colour per triangle from a fixed direction (towards (0.35, -0.5, 1)) with 0.3
/// ambient, no lights, shadows or exposure.
enum class Shading { kFlat, kShaded };

/// The camera's lighting. The defaults are the shipped workshop: a ceiling lamp 3 m above the
/// centre of the table (W's origin) casting shadows, a weaker skylight from above at an angle and
/// some ambient light.
struct Lighting {
  Shading shading = Shading::kShaded;
  double exposure = 1.0;
  double ambient = 0.3;
  std::vector<Light> lights = workshopLights();

  /// The default lights (see above).
  static std::vector<Light> workshopLights();
};

/// Bounds of the lighting fields (docs/scenario.md, "Limits").
inline constexpr int kMaxLights = 4;
inline constexpr double kMaxExposure = 100.0;
inline constexpr double kMaxAmbient = 1.0;
inline constexpr double kMaxLightIntensity = 1000.0;
inline constexpr double kMaxLightCoordinate_m = 100.0;

/// The first problem of `lighting` as "<field>: <what is wrong>" (field paths as in the scenario
/// file: "lights/1/intensity"), or "" when every field is within its bounds and at most one light
/// casts shadows.
std::string lightingProblem(const Lighting& lighting);

/// "flat" or "shaded".
const char* toString(Shading shading);

}  // namespace evb::sim
