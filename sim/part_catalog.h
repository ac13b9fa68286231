// The part catalogue (assets/parts/catalog.json): geometry, mass, inertia and colour of each class.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::sim {

/// One box of a part's geometry, in the object frame O (centre and full size, axis-aligned in O).
struct PartBox {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
};

/// Everything the world, the sensors and the planners need to know about one part class.
/// Frame O: origin at the centre of the bottom face of the bounding box, z up out of the grasp
/// face.
struct PartClassSpec {
  PartClass part_class = PartClass::kCoverPlateA;
  std::string material;                                           // "aluminium", "steel", "battery"
  std::vector<PartBox> boxes;                                     // union of boxes in O
  Eigen::Vector3d grasp_face_center_m = Eigen::Vector3d::Zero();  // in O, on the top face
  Eigen::Vector2d grasp_face_size_m = Eigen::Vector2d::Zero();    // along x and y of O
  Rgb color;
  // Derived at load time from the boxes and the density (or the given total mass):
  double mass_kg = 0.0;
  Eigen::Vector3d com_O_m = Eigen::Vector3d::Zero();           // centre of mass in O
  Eigen::Matrix3d inertia_com_kgm2 = Eigen::Matrix3d::Zero();  // about the COM, axes of O
  Eigen::Vector3d bbox_min_O_m = Eigen::Vector3d::Zero();      // bounding box in O
  Eigen::Vector3d bbox_max_O_m = Eigen::Vector3d::Zero();

  /// Height of the bounding box (the grasp face of a flat-lying part is at this z in O).
  double height_m() const { return bbox_max_O_m.z() - bbox_min_O_m.z(); }
  /// The class's geometry as renderable shapes in O (boxes with the class colour).
  std::vector<Shape> shapes() const;
};

/// The loaded part catalogue: one PartClassSpec per PartClass; load() validates every field.
/// Guarantees: every class of kAllPartClasses is present with positive mass and boxes.
class PartCatalog {
 public:
  /// Reads and validates a catalogue file; throws ScenarioError naming the JSON path.
  static PartCatalog load(const std::string& path);

  const PartClassSpec& at(PartClass part_class) const;
  const std::string& sourcePath() const { return source_path_; }

 private:
  std::array<PartClassSpec, 4> classes_{};
  std::string source_path_;
};

}  // namespace evb::sim
