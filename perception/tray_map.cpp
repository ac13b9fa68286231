// Height map of the tray floor from depth images, and its blobs (OpenCV connected components and
// minimum-area rectangles).
#include "perception/tray_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

namespace evb::perception {

namespace {

// Sample spacing of the floor when counting never-observed area in a camera's view.
constexpr double kCoarseStepM = 0.02;

struct PartSize {
  double length_m, width_m, height_m;
};

PartSize partSize(const ObjectModel& model) {
  const Eigen::Vector3d extent = model.bbox_max_O - model.bbox_min_O;
  return {std::max(extent.x(), extent.y()), std::min(extent.x(), extent.y()), extent.z()};
}

// The area of the model's upward faces at its full height (what a camera above sees of its top).
double topFaceArea(const ObjectModel& model) {
  double area = 0.0;
  for (const ModelFace& face : model.faces) {
    if (face.normal_O.z() < 0.99 || face.vertices.size() < 3) continue;
    if (std::abs(face.vertices.front().z() - model.bbox_max_O.z()) > 1e-4) continue;
    Eigen::Vector3d twice_area = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i + 1 < face.vertices.size(); ++i) {
      twice_area +=
          (face.vertices[i] - face.vertices[0]).cross(face.vertices[i + 1] - face.vertices[0]);
    }
    area += 0.5 * twice_area.norm();
  }
  return area;
}

bool inImage(const sim::CameraIntrinsics& intrinsics, const Eigen::Vector3d& p_C,
             double margin_px) {
  if (p_C.z() <= 0.05) return false;
  const ImagePoint uv = project(intrinsics, p_C);
  return uv.u >= margin_px && uv.v >= margin_px && uv.u <= intrinsics.width - margin_px &&
         uv.v <= intrinsics.height - margin_px;
}

}  // namespace

TrayMap::TrayMap(TrayFloor floor, TrayMapConfig config) : floor_(floor), config_(config) {
  if (config_.cell_m <= 0.0) throw std::invalid_argument("TrayMap: cell_m must be positive");
  const Eigen::Vector2d mapped =
      floor_.inner_size_m - Eigen::Vector2d::Constant(2.0 * config_.wall_margin_m);
  if (mapped.x() <= 0.0 || mapped.y() <= 0.0) {
    throw std::invalid_argument("TrayMap: the tray floor is smaller than its wall margins");
  }
  columns_ = static_cast<int>(std::floor(mapped.x() / config_.cell_m));
  rows_ = static_cast<int>(std::floor(mapped.y() / config_.cell_m));
  origin_W_ = floor_.center_W - 0.5 * config_.cell_m * Eigen::Vector2d(columns_, rows_);
  height_m_.assign(static_cast<std::size_t>(columns_) * rows_, 0.0F);
  observed_.assign(height_m_.size(), 0);
}

int TrayMap::index(const Eigen::Vector2d& p_W) const {
  const Eigen::Vector2d q = (p_W - origin_W_) / config_.cell_m;
  if (q.x() < 0.0 || q.y() < 0.0) return -1;
  const int column = static_cast<int>(q.x()), row = static_cast<int>(q.y());
  if (column >= columns_ || row >= rows_) return -1;
  return row * columns_ + column;
}

std::optional<double> TrayMap::heightAt(const Eigen::Vector2d& p_W) const {
  const int i = index(p_W);
  if (i < 0 || observed_[static_cast<std::size_t>(i)] == 0) return std::nullopt;
  return height_m_[static_cast<std::size_t>(i)];
}

Eigen::Vector2d TrayMap::cellCenter(int column, int row) const {
  return origin_W_ + config_.cell_m * Eigen::Vector2d(column + 0.5, row + 0.5);
}

void TrayMap::integrate(const std::vector<float>& depth_m, const sim::CameraIntrinsics& intrinsics,
                        const Eigen::Isometry3d& X_WC) {
  const std::size_t pixels = static_cast<std::size_t>(intrinsics.width) * intrinsics.height;
  if (depth_m.size() != pixels) {
    throw std::invalid_argument("TrayMap::integrate: the depth image has " +
                                std::to_string(depth_m.size()) + " pixels, the intrinsics " +
                                std::to_string(pixels));
  }
  std::vector<double> sum(height_m_.size(), 0.0);
  std::vector<int> count(height_m_.size(), 0);
  std::vector<double> top(height_m_.size(), -std::numeric_limits<double>::infinity());
  const Eigen::Matrix3d R = X_WC.linear();
  const Eigen::Vector3d t = X_WC.translation();
  for (int v = 0; v < intrinsics.height; ++v) {
    const double y_C = (v - intrinsics.cy) / intrinsics.fy;
    for (int u = 0; u < intrinsics.width; ++u) {
      const float d = depth_m[static_cast<std::size_t>(v) * intrinsics.width + u];
      if (!(d > 0.0F)) continue;
      const Eigen::Vector3d p_C((u - intrinsics.cx) / intrinsics.fx * d, y_C * d, d);
      const Eigen::Vector3d p_W = R * p_C + t;
      const int i = index(p_W.head<2>());
      if (i < 0) continue;
      const double height = p_W.z() - floor_.floor_z_m;
      sum[i] += height;
      ++count[i];
      const double sigma = config_.depth_noise_coeff * static_cast<double>(d) * d;
      top[i] = std::max(top[i], height - config_.top_noise_sigmas * sigma);
    }
  }
  for (std::size_t i = 0; i < height_m_.size(); ++i) {
    if (count[i] == 0) continue;
    // The mean decides whether the cell holds something (a part's edge across it must not grow
    // the part by a cell); the highest pixel, less the noise, how high it stands.
    const double mean = sum[i] / count[i];
    height_m_[i] =
        static_cast<float>(mean > config_.occupied_height_m ? std::max(mean, top[i]) : mean);
    observed_[i] = 1;
  }
}

void TrayMap::clearPart(const Eigen::Isometry3d& X_WO, const ObjectModel& model, double margin_m) {
  const Eigen::Vector3d lo = model.bbox_min_O - Eigen::Vector3d::Constant(margin_m);
  const Eigen::Vector3d hi = model.bbox_max_O + Eigen::Vector3d::Constant(margin_m);
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  for (int row = 0; row < rows_; ++row) {
    for (int column = 0; column < columns_; ++column) {
      const Eigen::Vector2d c = cellCenter(column, row);
      // The footprint test is made at the part's own height so a tilted part clears its shadow.
      const Eigen::Vector3d p_O = X_OW * Eigen::Vector3d(c.x(), c.y(), X_WO.translation().z());
      if (p_O.x() < lo.x() || p_O.x() > hi.x() || p_O.y() < lo.y() || p_O.y() > hi.y()) continue;
      const std::size_t i = static_cast<std::size_t>(row) * columns_ + column;
      height_m_[i] = 0.0F;
      observed_[i] = 1;
    }
  }
}

int TrayMap::label(std::vector<int>& labels) const {
  cv::Mat occupied(rows_, columns_, CV_8UC1, cv::Scalar(0));
  for (int row = 0; row < rows_; ++row) {
    for (int column = 0; column < columns_; ++column) {
      const std::size_t i = static_cast<std::size_t>(row) * columns_ + column;
      if (observed_[i] && height_m_[i] > config_.occupied_height_m) {
        occupied.at<std::uint8_t>(row, column) = 255;
      }
    }
  }
  cv::Mat image;
  const int count = cv::connectedComponents(occupied, image, 4, CV_32S);
  labels.assign(image.begin<int>(), image.end<int>());
  return count;
}

std::vector<int> TrayMap::regionLabels() const {
  std::vector<int> labels;
  label(labels);
  return labels;
}

std::vector<TrayBlob> TrayMap::blobs() const {
  std::vector<int> labels;
  const int count = label(labels);
  std::vector<std::vector<int>> cells(count);
  for (int i = 0; i < rows_ * columns_; ++i) {
    if (labels[i] != 0) cells[labels[i]].push_back(i);
  }
  const int max_hidden_steps =
      std::max(1, static_cast<int>(std::lround(config_.max_hidden_extent_m / config_.cell_m)));

  // The components large enough to be a part, and the never-observed cells next to each, breadth
  // first, as far as max_hidden_steps. Components that reach each other through never-observed
  // cells only are joined (union-find): nothing seen separates them.
  struct Component {
    std::vector<int> cells, hidden;
    bool unbounded = false;
  };
  std::vector<Component> components;
  std::vector<int> component_of_label(count, -1);
  for (int label = 1; label < count; ++label) {
    if (static_cast<int>(cells[label].size()) < config_.min_blob_cells) continue;
    component_of_label[label] = static_cast<int>(components.size());
    components.push_back({std::move(cells[label]), {}, false});
  }
  std::vector<int> root(components.size());
  for (std::size_t k = 0; k < root.size(); ++k) root[k] = static_cast<int>(k);
  const auto find = [&](int k) {
    while (root[k] != k) k = root[k] = root[root[k]];
    return k;
  };
  const auto join = [&](int a, int b) { root[find(a)] = find(b); };
  std::vector<int> visit_mark(static_cast<std::size_t>(rows_) * columns_, -1);
  std::vector<int> hidden_owner(visit_mark.size(), -1);  // the first component that reached it
  for (std::size_t k = 0; k < components.size(); ++k) {
    const int self = static_cast<int>(k);
    Component& component = components[k];
    std::vector<int> frontier = component.cells;
    for (const int i : frontier) visit_mark[i] = self;
    for (int step = 0; step <= max_hidden_steps && !frontier.empty(); ++step) {
      std::vector<int> next;
      for (const int i : frontier) {
        const int column = i % columns_, row = i / columns_;
        const int neighbours[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        for (const auto& n : neighbours) {
          const int nc = column + n[0], nr = row + n[1];
          if (nc < 0 || nr < 0 || nc >= columns_ || nr >= rows_) continue;  // the walls bound it
          const int j = nr * columns_ + nc;
          if (visit_mark[j] == self) continue;
          if (observed_[j]) {
            const int other = component_of_label[labels[j]];
            if (other >= 0 && other != self) join(self, other);
            continue;
          }
          if (step == max_hidden_steps) {
            component.unbounded = true;
            continue;
          }
          visit_mark[j] = self;
          if (hidden_owner[j] < 0) {
            hidden_owner[j] = self;
          } else {
            join(self, hidden_owner[j]);
          }
          next.push_back(j);
        }
      }
      component.hidden.insert(component.hidden.end(), next.begin(), next.end());
      frontier = std::move(next);
    }
  }

  const auto toPoint = [&](int i) {
    const Eigen::Vector2d c = cellCenter(i % columns_, i / columns_);
    return cv::Point2f(static_cast<float>(c.x()), static_cast<float>(c.y()));
  };
  // Cell centres span one cell less than the cells themselves.
  const auto sides = [&](const cv::RotatedRect& rect) {
    const double a = rect.size.width + config_.cell_m, b = rect.size.height + config_.cell_m;
    return std::pair{std::max(a, b), std::min(a, b)};
  };
  std::vector<std::uint8_t> hidden_taken(visit_mark.size(), 0);
  const auto makeBlob = [&](const std::vector<int>& members) {
    TrayBlob blob;
    blob.joined = members.size() > 1;
    std::vector<cv::Point2f> points;
    std::vector<int> hidden;
    bool unbounded = false;
    for (const int k : members) {
      for (const int i : components[k].cells) {
        points.push_back(toPoint(i));
        blob.cell_heights_m.push_back(height_m_[i]);
      }
      // Cells several members reached count once, and none the members themselves hold.
      for (const int i : components[k].hidden) {
        if (hidden_taken[i] == 0) {
          hidden_taken[i] = 1;
          hidden.push_back(i);
        }
      }
      unbounded = unbounded || components[k].unbounded;
    }
    for (const int i : hidden) hidden_taken[i] = 0;
    std::sort(blob.cell_heights_m.begin(), blob.cell_heights_m.end());
    blob.top_height_m = blob.cell_heights_m.back();
    blob.cell_area_m2 = config_.cell_m * config_.cell_m;
    const cv::RotatedRect rect = cv::minAreaRect(points);
    blob.center_W = Eigen::Vector2d(rect.center.x, rect.center.y);
    const auto [length, width] = sides(rect);
    blob.length_m = length;
    blob.width_m = width;
    const double angle = rect.angle * M_PI / 180.0;
    blob.yaw_rad = rect.size.width >= rect.size.height ? angle : angle + M_PI / 2.0;
    const Eigen::Vector2d along(std::cos(blob.yaw_rad), std::sin(blob.yaw_rad));
    const Eigen::Vector2d across(-along.y(), along.x());
    for (const auto& [sa, sb] : {std::pair{0.5, 0.5}, {-0.5, 0.5}, {-0.5, -0.5}, {0.5, -0.5}}) {
      blob.corners_W.push_back(blob.center_W + sa * blob.length_m * along +
                               sb * blob.width_m * across);
    }
    blob.complete = hidden.empty();
    if (unbounded) {
      blob.max_length_m = blob.max_width_m = std::numeric_limits<double>::infinity();
    } else if (blob.complete) {
      blob.max_length_m = blob.length_m;
      blob.max_width_m = blob.width_m;
    } else {
      for (const int i : hidden) points.push_back(toPoint(i));
      const auto [max_length, max_width] = sides(cv::minAreaRect(points));
      blob.max_length_m = max_length;
      blob.max_width_m = max_width;
    }
    return blob;
  };

  std::vector<TrayBlob> blobs;
  std::vector<std::vector<int>> groups(components.size());
  for (std::size_t k = 0; k < components.size(); ++k) {
    blobs.push_back(makeBlob({static_cast<int>(k)}));
    groups[find(static_cast<int>(k))].push_back(static_cast<int>(k));
  }
  for (const std::vector<int>& group : groups) {
    if (group.size() > 1) blobs.push_back(makeBlob(group));
  }
  std::sort(blobs.begin(), blobs.end(), [](const TrayBlob& x, const TrayBlob& y) {
    return x.length_m * x.width_m > y.length_m * y.width_m;
  });
  return blobs;
}

double TrayMap::unobservedAreaInView(const Eigen::Isometry3d& X_WC,
                                     const sim::CameraIntrinsics& intrinsics,
                                     double margin_px) const {
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  const int step = std::max(1, static_cast<int>(std::lround(kCoarseStepM / config_.cell_m)));
  const double sample_area = std::pow(step * config_.cell_m, 2);
  double area = 0.0;
  for (int row = step / 2; row < rows_; row += step) {
    for (int column = step / 2; column < columns_; column += step) {
      if (observed_[static_cast<std::size_t>(row) * columns_ + column]) continue;
      const Eigen::Vector2d c = cellCenter(column, row);
      if (inImage(intrinsics, X_CW * Eigen::Vector3d(c.x(), c.y(), floor_.floor_z_m), margin_px)) {
        area += sample_area;
      }
    }
  }
  return area;
}

double TrayMap::observedFraction() const {
  if (observed_.empty()) return 0.0;
  return static_cast<double>(std::count(observed_.begin(), observed_.end(), 1)) /
         static_cast<double>(observed_.size());
}

double TrayBlob::areaBetween(double low_m, double high_m) const {
  const auto lo = std::lower_bound(cell_heights_m.begin(), cell_heights_m.end(), low_m);
  const auto hi = std::upper_bound(cell_heights_m.begin(), cell_heights_m.end(), high_m);
  return hi > lo ? static_cast<double>(hi - lo) * cell_area_m2 : 0.0;
}

bool blobMayHold(const TrayBlob& blob, const ObjectModel& model,
                 const std::vector<const ObjectModel*>& others) {
  // The tolerance covers the 5 mm cells, a part's edges seen from the side and a tilted part.
  constexpr double kSizeTolerance = 0.03;
  // A module's top (35 mm) must not pass for a bracket's leg (60 mm).
  constexpr double kMinHeightShare = 0.75;
  const auto near = [](double a, double b) { return std::abs(a - b) <= kSizeTolerance; };
  const auto isExactly = [&](const PartSize& size) {
    return near(blob.length_m, size.length_m) && near(blob.width_m, size.width_m) &&
           near(blob.max_length_m, size.length_m) && near(blob.max_width_m, size.width_m) &&
           blob.top_height_m >= kMinHeightShare * size.height_m &&
           blob.top_height_m <= 1.5 * size.height_m;
  };
  const PartSize size = partSize(model);
  if (blob.top_height_m < kMinHeightShare * size.height_m) return false;
  if (blob.max_length_m < size.length_m - kSizeTolerance ||
      blob.max_width_m < size.width_m - kSizeTolerance) {
    return false;
  }
  // A broad flat top seen at its height; the 5 mm above it allow for noise and tilt.
  constexpr double kBroadTopM2 = 0.01, kTopShareSeen = 1.0 / 3.0;
  const double top_area = topFaceArea(model);
  if (top_area > kBroadTopM2 &&
      blob.areaBetween(kMinHeightShare * size.height_m, 1.5 * size.height_m + 0.005) <
          kTopShareSeen * top_area) {
    return false;
  }
  if (isExactly(size)) return true;
  for (const ObjectModel* other : others) {
    if (other && other->part_class != model.part_class && isExactly(partSize(*other))) {
      return false;
    }
  }
  return true;
}

bool blobInView(const TrayBlob& blob, double floor_z_m, const Eigen::Isometry3d& X_WC,
                const sim::CameraIntrinsics& intrinsics, double margin_px, double low_m,
                double high_m) {
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  for (const Eigen::Vector2d& corner : blob.corners_W) {
    for (const double z : {floor_z_m + low_m, floor_z_m + std::min(high_m, blob.top_height_m)}) {
      if (!inImage(intrinsics, X_CW * Eigen::Vector3d(corner.x(), corner.y(), z), margin_px)) {
        return false;
      }
    }
  }
  return !blob.corners_W.empty();
}

std::pair<double, double> initPointHeights(const ObjectModel& model) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const InitPoint& point : model.init_points) {
    low = std::min(low, point.p_O.z() - model.bbox_min_O.z());
    high = std::max(high, point.p_O.z() - model.bbox_min_O.z());
  }
  if (model.init_points.empty()) return {0.0, 0.0};
  return {low, high};
}

}  // namespace evb::perception
