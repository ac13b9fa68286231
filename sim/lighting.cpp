// The camera's default workshop lights and the bounds check of a Lighting.
#include "sim/lighting.h"

#include <cmath>
#include <sstream>

namespace evb::sim {
namespace {

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

std::vector<Light> Lighting::workshopLights() {
  // The ceiling lamp: 3 m above the table centre, so the tray floor (0.55 m) gets 0.5 at its
  // centre and 0.38 at the ends of a 2.2 m tray; the arm's shadow falls outwards, away from the
  // centre. The skylight and the ambient light (light from the hall's walls and ceiling) fill the
  // shadows to about half the lit level: with darker shadows (0.38 of lit) the robot's own
  // initialisation of the L-brackets, whose flanges cast a strip of shadow beside their edge,
  // fell back to the operator for six of the seven in case A.
  Light lamp;
  lamp.kind = Light::Kind::kPoint;
  lamp.position_W = Eigen::Vector3d(0.0, 0.0, 3.0);
  lamp.intensity = 3.0;
  lamp.shadows = true;
  Light sky;
  sky.kind = Light::Kind::kDirectional;
  sky.direction_W = Eigen::Vector3d(0.3, 0.4, -1.0);
  sky.intensity = 0.35;
  return {lamp, sky};
}

std::string lightingProblem(const Lighting& lighting) {
  if (!(lighting.exposure > 0.0 && lighting.exposure <= kMaxExposure)) {
    return "exposure: expected a value in (0, " + number(kMaxExposure) + "], got " +
           number(lighting.exposure);
  }
  if (!(lighting.ambient >= 0.0 && lighting.ambient <= kMaxAmbient)) {
    return "ambient: expected a value in [0, " + number(kMaxAmbient) + "], got " +
           number(lighting.ambient);
  }
  if (lighting.lights.size() > static_cast<std::size_t>(kMaxLights)) {
    return "lights: at most " + std::to_string(kMaxLights) + " lights, got " +
           std::to_string(lighting.lights.size());
  }
  int shadow_casters = 0;
  for (std::size_t i = 0; i < lighting.lights.size(); ++i) {
    const Light& light = lighting.lights[i];
    const std::string where = "lights/" + std::to_string(i) + "/";
    if (!(light.intensity >= 0.0 && light.intensity <= kMaxLightIntensity)) {
      return where + "intensity: expected a value in [0, " + number(kMaxLightIntensity) +
             "], got " + number(light.intensity);
    }
    if (light.kind == Light::Kind::kPoint) {
      if (!finite(light.position_W) ||
          light.position_W.cwiseAbs().maxCoeff() > kMaxLightCoordinate_m) {
        return where + "position_m: each coordinate must be in [-" + number(kMaxLightCoordinate_m) +
               ", " + number(kMaxLightCoordinate_m) + "] m";
      }
    } else if (!finite(light.direction_W) || light.direction_W.norm() < 1e-9) {
      return where + "direction: expected a non-zero finite vector";
    }
    if (light.shadows && ++shadow_casters > 1) {
      return where + "shadows: only one light may cast shadows";
    }
  }
  return "";
}

const char* toString(Shading shading) { return shading == Shading::kFlat ? "flat" : "shaded"; }

}  // namespace evb::sim
