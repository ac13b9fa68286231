// Loads assets/parts/catalog.json and derives mass, centre of mass and inertia from the boxes.
#include "sim/part_catalog.h"

#include <stdexcept>

#include "sim/detail/json_reader.h"
#include "sim/scenario_error.h"

namespace evb::sim {

namespace {
constexpr double kMaxPartExtent_m = 2.0;  // box and grasp-face sizes, and centres' distance from O
}  // namespace

std::vector<Shape> PartClassSpec::shapes() const {
  std::vector<Shape> out;
  for (const PartBox& box : boxes) {
    Shape s;
    s.kind = Shape::Kind::kBox;
    s.half_extents_m = 0.5 * box.size_m;
    s.X_BS = Eigen::Isometry3d::Identity();
    s.X_BS.translation() = box.center_m;
    s.color = color;
    out.push_back(s);
  }
  return out;
}

PartCatalog PartCatalog::load(const std::string& path) {
  using detail::JsonNode;
  nlohmann::json doc = JsonNode::parseFile(path);
  JsonNode root(doc, path, "");
  root.allowOnly({"classes"});
  JsonNode classes = root.at("classes");
  PartCatalog catalog;
  catalog.source_path_ = path;
  for (const std::string& name : classes.keys()) {
    JsonNode c = classes.at(name);
    auto part_class = partClassFromString(name);
    if (!part_class) c.fail("unknown part class \"" + name + "\"");
    c.allowOnly({"material", "density_kgpm3", "mass_kg", "boxes", "grasp_face", "color"});
    PartClassSpec spec;
    spec.part_class = *part_class;
    spec.material = c.string("material");
    spec.color = c.at("color").color();
    JsonNode boxes = c.at("boxes");
    if (boxes.size() == 0) boxes.fail("expected at least one box");
    double volume = 0.0;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      JsonNode b = boxes.at(i);
      b.allowOnly({"center_m", "size_m"});
      // A part the gripper can carry: boxes of at most 2 m within 2 m of O (a 1e308 m box would
      // give an infinite mass and a NaN inertia).
      PartBox box{b.at("center_m").vec3In(-kMaxPartExtent_m, kMaxPartExtent_m),
                  b.at("size_m").sizes3(kMaxPartExtent_m)};
      volume += box.size_m.prod();
      spec.boxes.push_back(box);
    }
    bool has_density = c.has("density_kgpm3"), has_mass = c.has("mass_kg");
    if (has_density == has_mass)
      c.fail("expected exactly one of \"density_kgpm3\" and \"mass_kg\"");
    double density = has_density ? c.positive("density_kgpm3") : c.positive("mass_kg") / volume;
    // Mass properties of the union (boxes must not overlap much; the catalogue's do not).
    spec.mass_kg = 0.0;
    Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
    spec.bbox_min_O_m = Eigen::Vector3d::Constant(1e9);
    spec.bbox_max_O_m = Eigen::Vector3d::Constant(-1e9);
    for (const PartBox& box : spec.boxes) {
      double m = density * box.size_m.prod();
      spec.mass_kg += m;
      first_moment += m * box.center_m;
      spec.bbox_min_O_m = spec.bbox_min_O_m.cwiseMin(box.center_m - 0.5 * box.size_m);
      spec.bbox_max_O_m = spec.bbox_max_O_m.cwiseMax(box.center_m + 0.5 * box.size_m);
    }
    spec.com_O_m = first_moment / spec.mass_kg;
    spec.inertia_com_kgm2.setZero();
    for (const PartBox& box : spec.boxes) {
      double m = density * box.size_m.prod();
      const Eigen::Vector3d& s = box.size_m;
      Eigen::Matrix3d I_box = Eigen::Matrix3d::Zero();
      I_box(0, 0) = m / 12.0 * (s.y() * s.y() + s.z() * s.z());
      I_box(1, 1) = m / 12.0 * (s.x() * s.x() + s.z() * s.z());
      I_box(2, 2) = m / 12.0 * (s.x() * s.x() + s.y() * s.y());
      Eigen::Vector3d d = box.center_m - spec.com_O_m;  // parallel axis theorem
      I_box += m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
      spec.inertia_com_kgm2 += I_box;
    }
    JsonNode g = c.at("grasp_face");
    g.allowOnly({"center_m", "size_m"});
    spec.grasp_face_center_m = g.at("center_m").vec3In(-kMaxPartExtent_m, kMaxPartExtent_m);
    spec.grasp_face_size_m = g.at("size_m").sizes2(kMaxPartExtent_m);
    catalog.classes_[static_cast<std::size_t>(*part_class)] = spec;
    catalog.classes_[static_cast<std::size_t>(*part_class)].part_class = *part_class;
  }
  for (PartClass pc : kAllPartClasses) {
    if (catalog.classes_[static_cast<std::size_t>(pc)].boxes.empty()) {
      classes.fail("missing class \"" + std::string(toString(pc)) + "\"");
    }
  }
  return catalog;
}

const PartClassSpec& PartCatalog::at(PartClass part_class) const {
  return classes_.at(static_cast<std::size_t>(part_class));
}

}  // namespace evb::sim
