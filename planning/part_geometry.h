// The geometry of the part classes as the grasp planner needs it, read from the part catalogue
// (assets/parts/catalog.json): collision shapes in the object frame O and the grasp face.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::planning {

/// One class's shapes in O (origin at the centre of the bottom face, z up out of the grasp face)
/// and its top grasp face (centre in O, size along x and y of O).
struct PartGeometry {
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  std::vector<sim::Shape> shapes_O;
  Eigen::Vector3d grasp_face_center_O = Eigen::Vector3d::Zero();
  Eigen::Vector2d grasp_face_size_m = Eigen::Vector2d::Zero();
  double height_m = 0.0;  // top of the bounding box above O
};

/// Reads every class of the catalogue; throws PlanningError naming the file and JSON path.
std::map<sim::PartClass, PartGeometry> loadPartGeometries(const std::string& catalog_path);

}  // namespace evb::planning
