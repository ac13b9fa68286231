// The CAD model of a part class as the tracker and the operator page see it: the .cao polyhedron,
// the ordered init points with their labels, the class's rotational symmetries and its picture.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::perception {

using sim::ImagePoint;

/// One init point: where the operator clicks, in the object frame O, and what to tell them.
struct InitPoint {
  Eigen::Vector3d p_O = Eigen::Vector3d::Zero();
  std::string label;  // e.g. "top corner, left end of the long side facing the camera"
};

/// A planar face of the model, its vertices counter-clockwise seen from outside (in O).
struct ModelFace {
  std::vector<Eigen::Vector3d> vertices;
  Eigen::Vector3d normal_O = Eigen::Vector3d::UnitZ();  // outward unit normal
};

/// The model of one part class loaded from assets/models/<class>.cao and <class>.init.
/// Guarantees: at least 4 init points, closed-polygon faces with outward normals, and
/// `symmetries` always starting with the identity.
struct ObjectModel {
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  std::string cao_path;
  std::string init_path;
  std::string picture_path;  // PNG marking each init point and its order
  std::vector<Eigen::Vector3d> vertices_O;
  std::vector<ModelFace> faces;
  std::vector<InitPoint> init_points;
  /// Rigid motions S with X_CO * S describing the same occupied space (identity first); found by
  /// testing the rotation by pi about z of O on the vertex set.
  std::vector<Eigen::Isometry3d> symmetries;
  Eigen::Vector3d bbox_min_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max_O = Eigen::Vector3d::Zero();

  /// Loads <models_dir>/<class>.{cao,init}; throws PerceptionError naming the file and line.
  static ObjectModel load(const std::string& models_dir, sim::PartClass part_class);
};

/// Parses the subset of ViSP's .cao V1 format we write (points and faces from points; no lines,
/// cylinders or circles). Throws PerceptionError naming the file and line.
void parseCaoFile(const std::string& path, std::vector<Eigen::Vector3d>& vertices,
                  std::vector<ModelFace>& faces);

/// Parses a ViSP .init file: the count, then one "x y z" per line; a trailing "# text" is the
/// point's label. Throws PerceptionError naming the file and line.
std::vector<InitPoint> parseInitFile(const std::string& path);

/// The default models folder, <source_root>/assets/models.
std::string defaultModelsDir(const std::string& source_root);

/// Projects p_C (camera frame) with the pinhole intrinsics; no check that z > 0.
ImagePoint project(const sim::CameraIntrinsics& intrinsics, const Eigen::Vector3d& p_C);

}  // namespace evb::perception
