// Reads the boxes and grasp face of every class from the part catalogue JSON.
#include "planning/part_geometry.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "planning/planning_error.h"

namespace evb::planning {
namespace {

Eigen::Vector3d vec3(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw PlanningError(where + ": expected an array of 3 numbers");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

}  // namespace

std::map<sim::PartClass, PartGeometry> loadPartGeometries(const std::string& catalog_path) {
  std::ifstream in(catalog_path);
  if (!in) throw PlanningError(catalog_path + ": cannot open the part catalogue");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw PlanningError(catalog_path + ": invalid JSON: " + e.what());
  }
  std::map<sim::PartClass, PartGeometry> out;
  for (sim::PartClass c : sim::kAllPartClasses) {
    const std::string name(sim::toString(c));
    const std::string where = catalog_path + ": /classes/" + name;
    const auto it = json.find("classes");
    if (it == json.end() || !it->contains(name)) throw PlanningError(where + " is missing");
    const auto& spec = (*it)[name];
    PartGeometry g;
    g.part_class = c;
    if (!spec.contains("boxes") || !spec["boxes"].is_array() || spec["boxes"].empty())
      throw PlanningError(where + "/boxes: expected a non-empty array");
    for (std::size_t b = 0; b < spec["boxes"].size(); ++b) {
      const std::string wb = where + "/boxes/" + std::to_string(b);
      const auto& box = spec["boxes"][b];
      sim::Shape shape;
      shape.kind = sim::Shape::Kind::kBox;
      shape.X_BS.translation() = vec3(box.value("center_m", nlohmann::json()), wb + "/center_m");
      shape.half_extents_m = 0.5 * vec3(box.value("size_m", nlohmann::json()), wb + "/size_m");
      g.height_m = std::max(g.height_m, shape.X_BS.translation().z() + shape.half_extents_m.z());
      g.shapes_O.push_back(shape);
    }
    const auto face = spec.value("grasp_face", nlohmann::json());
    g.grasp_face_center_O =
        vec3(face.value("center_m", nlohmann::json()), where + "/grasp_face/center_m");
    const auto size = face.value("size_m", nlohmann::json());
    if (!size.is_array() || size.size() != 2 || !size[0].is_number() || !size[1].is_number())
      throw PlanningError(where + "/grasp_face/size_m: expected an array of 2 numbers");
    g.grasp_face_size_m = {size[0].get<double>(), size[1].get<double>()};
    out[c] = g;
  }
  return out;
}

}  // namespace evb::planning
