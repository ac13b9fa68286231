// Loading the base's navigation parameters from the robot JSON.
#include "planning/nav_types.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "planning/planning_error.h"

namespace evb::planning {

NavRobotParams loadNavRobotParams(const std::string& json_path) {
  std::ifstream in(json_path);
  if (!in) throw PlanningError(json_path + ": cannot open the robot JSON");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw PlanningError(json_path + ": invalid JSON: " + e.what());
  }
  auto number = [&](const nlohmann::json& obj, const char* key, const std::string& where) {
    if (!obj.contains(key) || !obj[key].is_number() || obj[key].get<double>() <= 0.0) {
      throw PlanningError(json_path + ": " + where + "/" + key + ": expected a positive number");
    }
    return obj[key].get<double>();
  };
  if (!j.contains("base") || !j["base"].is_object()) {
    throw PlanningError(json_path + ": /base: expected an object");
  }
  const auto& base = j["base"];
  NavRobotParams p;
  p.limits.max_linear_speed_mps = number(base, "max_linear_speed_mps", "/base");
  p.limits.max_angular_speed_radps = number(base, "max_angular_speed_radps", "/base");
  p.limits.max_linear_accel_mps2 = number(base, "max_linear_accel_mps2", "/base");
  p.limits.max_angular_accel_radps2 = number(base, "max_angular_accel_radps2", "/base");
  if (!base.contains("footprint_m") || !base["footprint_m"].is_array() ||
      base["footprint_m"].size() != 2 || !base["footprint_m"][0].is_number() ||
      !base["footprint_m"][1].is_number()) {
    throw PlanningError(json_path + ": /base/footprint_m: expected [length, width] in metres");
  }
  p.footprint.length_m = base["footprint_m"][0].get<double>();
  p.footprint.width_m = base["footprint_m"][1].get<double>();
  return p;
}

double pathLength(const Path2& path) {
  double s = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    s += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
  }
  return s;
}

}  // namespace evb::planning
