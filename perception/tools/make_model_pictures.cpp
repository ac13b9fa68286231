// Draws assets/models/<class>.png: the part in a perspective view with its init points numbered in
// click order, for the operator page. Usage: evb_make_model_pictures <models_dir>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "perception/object_model.h"
#include "perception/perception_error.h"

namespace {

using evb::perception::ObjectModel;

constexpr int kWidth = 360;
constexpr int kHeight = 270;

// The view the labels assume: from above the long side with points 1-2 (plates, module) or from
// the free edge of the base with the leg behind (bracket).
Eigen::Isometry3d viewPose(const ObjectModel& model) {
  const Eigen::Vector3d centre = 0.5 * (model.bbox_min_O + model.bbox_max_O);
  const double size = (model.bbox_max_O - model.bbox_min_O).norm();
  const bool from_plus_y = model.part_class == evb::sim::PartClass::kLBracket;
  const double elevation = 50.0 * M_PI / 180.0;
  const double side = from_plus_y ? 1.0 : -1.0;
  const Eigen::Vector3d eye =
      centre + 2.0 * size * Eigen::Vector3d(0.25, side * std::cos(elevation), std::sin(elevation));
  const Eigen::Vector3d z = (centre - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X_OC = Eigen::Isometry3d::Identity();
  X_OC.linear() << x, y, z;
  X_OC.translation() = eye;
  return X_OC;
}

void draw(const ObjectModel& model, const std::string& out_path) {
  const Eigen::Isometry3d X_CO = viewPose(model).inverse();
  const auto normalised = [&](const Eigen::Vector3d& p_O) {
    const Eigen::Vector3d p = X_CO * p_O;
    return Eigen::Vector2d(p.x() / p.z(), p.y() / p.z());
  };
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const auto& v : model.vertices_O) {
    lo = lo.cwiseMin(normalised(v));
    hi = hi.cwiseMax(normalised(v));
  }
  const double scale =
      std::min((kWidth - 80) / (hi.x() - lo.x()), (kHeight - 90) / (hi.y() - lo.y()));
  const Eigen::Vector2d offset(0.5 * kWidth - scale * 0.5 * (lo.x() + hi.x()),
                               0.5 * kHeight + 12 - scale * 0.5 * (lo.y() + hi.y()));
  const auto pixel = [&](const Eigen::Vector3d& p_O) {
    const Eigen::Vector2d q = scale * normalised(p_O) + offset;
    return cv::Point(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
  };

  cv::Mat image(kHeight, kWidth, CV_8UC3, cv::Scalar(235, 235, 235));
  // Painter's algorithm over the faces turned towards the viewer, far ones first.
  std::vector<std::pair<double, std::size_t>> order;
  const Eigen::Vector3d eye_O = viewPose(model).translation();
  for (std::size_t f = 0; f < model.faces.size(); ++f) {
    const auto& face = model.faces[f];
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& v : face.vertices) centroid += v;
    centroid /= static_cast<double>(face.vertices.size());
    if (face.normal_O.dot(eye_O - centroid) <= 0.0) continue;
    order.emplace_back((X_CO * centroid).z(), f);
  }
  std::sort(order.rbegin(), order.rend());
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.5, 1.0).normalized();
  for (const auto& [depth, f] : order) {
    const auto& face = model.faces[f];
    std::vector<cv::Point> polygon;
    for (const auto& v : face.vertices) polygon.push_back(pixel(v));
    const double shade = 0.45 + 0.5 * std::max(0.0, face.normal_O.dot(light));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{polygon},
                 cv::Scalar(200 * shade, 170 * shade, 140 * shade), cv::LINE_AA);
    cv::polylines(image, std::vector<std::vector<cv::Point>>{polygon}, true, cv::Scalar(60, 60, 60),
                  1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < model.init_points.size(); ++i) {
    const cv::Point p = pixel(model.init_points[i].p_O);
    cv::circle(image, p, 7, cv::Scalar(0, 0, 220), 2, cv::LINE_AA);
    const cv::Point text = p + cv::Point(i % 2 == 0 ? -20 : 9, i < 4 ? -8 : 18);
    cv::putText(image, std::to_string(i + 1), text, cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 0, 200), 2, cv::LINE_AA);
  }
  cv::putText(image, std::string(evb::sim::toString(model.part_class)) + ": click in this order",
              cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(30, 30, 30), 1,
              cv::LINE_AA);
  if (!cv::imwrite(out_path, image)) {
    throw evb::perception::PerceptionError(out_path + ": cannot write the picture");
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <models_dir>\n", argv[0]);
    return 2;
  }
  try {
    for (const auto cls : evb::sim::kAllPartClasses) {
      const auto model = ObjectModel::load(argv[1], cls);
      draw(model, model.picture_path);
      std::printf("wrote %s\n", model.picture_path.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
