// Test and benchmark helper: mission-like rendered views of a part lying in the battery tray among
// other parts, through sim's Embree RGB-D camera. Part geometry comes from
// assets/parts/catalog.json.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "perception/object_model.h"
#include "sim/sensors.h"
#include "sim/types.h"

namespace evb::perception::test {

/// One box of a class in its object frame, read from the catalogue.
struct CatalogBox {
  Eigen::Vector3d center_O;
  Eigen::Vector3d size;
};

struct CatalogClass {
  std::vector<CatalogBox> boxes;
  sim::Rgb color;
};

inline std::string catalogPath(const std::string& source_root) {
  return source_root + "/assets/parts/catalog.json";
}

inline CatalogClass readCatalogClass(const std::string& catalog_path, sim::PartClass part_class) {
  std::ifstream in(catalog_path);
  if (!in) throw std::runtime_error(catalog_path + ": cannot open");
  const auto json = nlohmann::json::parse(in);
  const auto& c = json.at("classes").at(std::string(sim::toString(part_class)));
  CatalogClass out;
  for (const auto& b : c.at("boxes")) {
    const auto& ctr = b.at("center_m");
    const auto& size = b.at("size_m");
    out.boxes.push_back(
        {Eigen::Vector3d(ctr[0], ctr[1], ctr[2]), Eigen::Vector3d(size[0], size[1], size[2])});
  }
  const auto& col = c.at("color");
  out.color = {col[0].get<float>(), col[1].get<float>(), col[2].get<float>()};
  return out;
}

inline sim::Shape boxShape(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                           sim::Rgb color) {
  sim::Shape s;
  s.kind = sim::Shape::Kind::kBox;
  s.half_extents_m = 0.5 * size;
  s.X_BS = Eigen::Isometry3d::Identity();
  s.X_BS.translation() = center;
  s.color = color;
  return s;
}

inline Eigen::Isometry3d flatPose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

/// Camera optical frame at `eye` looking at `target` (image x roughly along the horizontal).
inline Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                double roll_rad = 0.0) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() << x, y, z;
  X_WC.linear() = X_WC.linear() * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ());
  X_WC.translation() = eye;
  return X_WC;
}

struct PlacedPart {
  sim::PartClass part_class;
  Eigen::Isometry3d X_WO;
};

/// A rendered view with the ground truth the simulated operator and the metrics need.
struct TrayView {
  sim::RgbdFrame frame;
  PlacedPart target;
  std::vector<PlacedPart> others;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_CO_true = Eigen::Isometry3d::Identity();
};

/// The tray (floor top at z = 0.55 m, as in the shipped scenarios) on its table, parts, and the
/// Embree camera, lit by `lighting` (the shipped workshop's lamp above the tray by default).
class TrayScene {
 public:
  static constexpr double kFloorZ = 0.55;

  TrayScene(std::uint64_t seed, const std::string& source_root,
            const sim::Lighting& lighting = sim::Lighting{})
      : sensors_(options(seed, lighting)) {
    for (const auto cls : sim::kAllPartClasses) {
      classes_[static_cast<std::size_t>(cls)] = readCatalogClass(catalogPath(source_root), cls);
    }
  }

  /// Renders the scene with `parts` (first = target) from X_WC.
  TrayView render(const std::vector<PlacedPart>& parts, const Eigen::Isometry3d& X_WC) {
    sim::SceneGeometry scene;
    scene.structure_version = ++structure_version_;
    // Fresh ids and pose versions per view: the Embree mirror keys its instances on both.
    int id = next_body_id_;
    const auto add = [&](const std::string& name, sim::BodyKind kind,
                         const Eigen::Isometry3d& X_WB) -> sim::SceneBody& {
      sim::SceneBody body;
      body.id = id++;
      body.name = name;
      body.kind = kind;
      body.X_WB = X_WB;
      body.pose_version = static_cast<std::uint64_t>(id);
      scene.bodies.push_back(body);
      return scene.bodies.back();
    };
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    add("floor", sim::BodyKind::kStatic, I)
        .shapes.push_back(boxShape({0, 0, -0.01}, {8, 8, 0.02}, {0.45, 0.45, 0.42}));
    add("table", sim::BodyKind::kStatic, I)
        .shapes.push_back(boxShape({0, 0, 0.27}, {1.7, 1.3, 0.54}, {0.35, 0.33, 0.3}));
    auto& tray = add("tray", sim::BodyKind::kStatic, I);
    const sim::Rgb tray_color{0.15f, 0.15f, 0.18f};
    tray.shapes.push_back(boxShape({0, 0, 0.545}, {1.64, 1.24, 0.01}, tray_color));
    for (int s : {-1, 1}) {
      tray.shapes.push_back(boxShape({s * 0.81, 0, 0.575}, {0.02, 1.24, 0.05}, tray_color));
      tray.shapes.push_back(boxShape({0, s * 0.61, 0.575}, {1.6, 0.02, 0.05}, tray_color));
    }
    std::array<int, 4> counts{};
    for (const auto& part : parts) {
      const auto cls = static_cast<std::size_t>(part.part_class);
      auto& body =
          add(std::string(sim::toString(part.part_class)) + "_" + std::to_string(++counts[cls]),
              sim::BodyKind::kPart, part.X_WO);
      for (const auto& b : classes_[cls].boxes) {
        body.shapes.push_back(boxShape(b.center_O, b.size, classes_[cls].color));
      }
    }
    next_body_id_ = id;
    sensors_.sync(scene);
    TrayView view;
    sensors_.renderRgbd(X_WC, 0.0, view.frame);
    view.target = parts.front();
    view.others.assign(parts.begin() + 1, parts.end());
    view.X_WC = X_WC;
    view.X_CO_true = X_WC.inverse() * parts.front().X_WO;
    return view;
  }

  /// A random mission-like view of a part of `model`'s class: the part somewhere on the tray at a
  /// random yaw, `n_others` other parts around it, the camera 0.4-1.0 m above it looking down or
  /// obliquely (up to ~35 deg), with every init point and bounding-box corner inside the image.
  TrayView randomView(const ObjectModel& model, std::mt19937_64& rng, int n_others = 4) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> gauss(0.0, 1.0);
    const sim::CameraIntrinsics K;
    for (int attempt = 0; attempt < 500; ++attempt) {
      std::vector<PlacedPart> parts;
      parts.push_back({model.part_class, flatPose(-0.4 + 0.8 * unit(rng), -0.3 + 0.6 * unit(rng),
                                                  kFloorZ, 2 * M_PI * unit(rng))});
      const Eigen::Vector3d centre = parts[0].X_WO * (0.5 * (model.bbox_min_O + model.bbox_max_O));
      const double height = 0.4 + 0.6 * unit(rng);
      const double azimuth = 2 * M_PI * unit(rng);
      const double offset = 0.7 * height * unit(rng);
      const Eigen::Vector3d eye =
          centre + Eigen::Vector3d(offset * std::cos(azimuth), offset * std::sin(azimuth), height);
      const Eigen::Vector3d look =
          centre + Eigen::Vector3d(0.04 * gauss(rng), 0.04 * gauss(rng), 0);
      const Eigen::Isometry3d X_WC = lookAt(eye, look, 0.35 * gauss(rng));
      const Eigen::Isometry3d X_CO = X_WC.inverse() * parts[0].X_WO;
      bool fits = true;
      std::vector<Eigen::Vector3d> check;
      for (const auto& ip : model.init_points) check.push_back(ip.p_O);
      for (const auto& v : model.vertices_O) check.push_back(v);
      for (const auto& p : check) {
        const Eigen::Vector3d p_C = X_CO * p;
        const ImagePoint q = project(K, p_C);
        fits = fits && p_C.z() > 0.25 && q.u > 15 && q.v > 15 && q.u < K.width - 16 &&
               q.v < K.height - 16;
      }
      if (!fits) continue;
      // Other parts: random classes, no overlap (bounding circles) and inside the tray.
      for (int k = 0, tries = 0; k < n_others && tries < 200; ++tries) {
        const auto cls = sim::kAllPartClasses[static_cast<std::size_t>(unit(rng) * 4) % 4];
        const PlacedPart other{cls, flatPose(-0.75 + 1.5 * unit(rng), -0.55 + 1.1 * unit(rng),
                                             kFloorZ, 2 * M_PI * unit(rng))};
        const double r_other = radius(cls);
        bool ok = std::abs(other.X_WO.translation().x()) + r_other < 0.8 &&
                  std::abs(other.X_WO.translation().y()) + r_other < 0.6;
        for (const auto& p : parts) {
          ok = ok && (p.X_WO.translation() - other.X_WO.translation()).norm() >
                         radius(p.part_class) + r_other + 0.02;
        }
        if (ok) {
          parts.push_back(other);
          ++k;
        }
      }
      return render(parts, X_WC);
    }
    throw std::runtime_error("TrayScene: no view fits the part in the image");
  }

  double radius(sim::PartClass cls) const {
    double r = 0.0;
    for (const auto& b : classes_[static_cast<std::size_t>(cls)].boxes) {
      r = std::max(r, (b.center_O.head<2>().cwiseAbs() + 0.5 * b.size.head<2>()).norm());
    }
    return r;
  }

 private:
  static sim::SensorsOptions options(std::uint64_t seed, const sim::Lighting& lighting) {
    sim::SensorsOptions o = sim::SensorsOptions::kmrIiwaDefaults();
    o.seed = seed;
    o.camera.lighting = lighting;
    o.camera.threads = 1;
    o.lasers.clear();
    return o;
  }

  sim::Sensors sensors_;
  std::array<CatalogClass, 4> classes_;
  std::uint64_t structure_version_ = 0;
  int next_body_id_ = 0;
};

}  // namespace evb::perception::test
