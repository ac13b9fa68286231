// OccupancyMap queries and the distance transform shared by the costmap and AMCL.
#include "planning/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "planning/nav_types.h"
#include "planning/planning_error.h"

namespace evb::planning {

std::vector<float> distanceTransformCells(const std::vector<std::uint8_t>& obstacle, int width,
                                          int height) {
  // OpenCV measures the distance to the nearest zero pixel: free cells are non-zero.
  cv::Mat free_mask(height, width, CV_8UC1);
  for (int iy = 0; iy < height; ++iy) {
    auto* row = free_mask.ptr<std::uint8_t>(iy);
    for (int ix = 0; ix < width; ++ix) {
      row[ix] = obstacle[static_cast<std::size_t>(iy) * width + ix] ? 0 : 255;
    }
  }
  std::vector<float> out(static_cast<std::size_t>(width) * height);
  bool any_obstacle = std::any_of(obstacle.begin(), obstacle.end(), [](auto v) { return v != 0; });
  if (!any_obstacle) {
    std::fill(out.begin(), out.end(), static_cast<float>(width + height));
    return out;
  }
  cv::Mat dist(height, width, CV_32FC1, out.data());
  cv::distanceTransform(free_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  return out;
}

double bilinear(const std::vector<float>& grid, int width, int height, double cx, double cy) {
  cx = std::clamp(cx, 0.0, width - 1.0);
  cy = std::clamp(cy, 0.0, height - 1.0);
  int x0 = std::min(static_cast<int>(cx), width - 2 < 0 ? 0 : width - 2);
  int y0 = std::min(static_cast<int>(cy), height - 2 < 0 ? 0 : height - 2);
  int x1 = std::min(x0 + 1, width - 1);
  int y1 = std::min(y0 + 1, height - 1);
  double fx = cx - x0, fy = cy - y0;
  auto at = [&](int x, int y) {
    return static_cast<double>(grid[static_cast<std::size_t>(y) * width + x]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) +
         fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
}

OccupancyMap::OccupancyMap(sim::OccupancyGrid grid, bool unknown_is_occupied)
    : grid_(std::move(grid)) {
  if (grid_.width <= 0 || grid_.height <= 0 || grid_.resolution_m <= 0.0) {
    throw PlanningError("OccupancyMap: expected a positive width, height and resolution, got " +
                        std::to_string(grid_.width) + " x " + std::to_string(grid_.height));
  }
  if (grid_.cells.size() != static_cast<std::size_t>(grid_.width) * grid_.height) {
    throw PlanningError("OccupancyMap: cells has " + std::to_string(grid_.cells.size()) +
                        " values, expected width * height");
  }
  if (std::abs(grid_.origin.yaw) > 1e-9) {
    throw PlanningError("OccupancyMap: origin yaw must be 0 (axis-aligned map)");
  }
  occupied_.resize(grid_.cells.size());
  for (std::size_t i = 0; i < grid_.cells.size(); ++i) {
    std::int8_t v = grid_.cells[i];
    occupied_[i] = (v >= 50 || (v < 0 && unknown_is_occupied)) ? 1 : 0;
  }
  distance_m_ = distanceTransformCells(occupied_, grid_.width, grid_.height);
  for (float& d : distance_m_) d *= static_cast<float>(grid_.resolution_m);
}

Cell OccupancyMap::worldToCell(double x, double y) const {
  return {static_cast<int>(std::floor((x - grid_.origin.x) / grid_.resolution_m)),
          static_cast<int>(std::floor((y - grid_.origin.y) / grid_.resolution_m))};
}

Eigen::Vector2d OccupancyMap::cellCenter(int ix, int iy) const {
  return {grid_.origin.x + (ix + 0.5) * grid_.resolution_m,
          grid_.origin.y + (iy + 0.5) * grid_.resolution_m};
}

bool OccupancyMap::occupied(int ix, int iy) const {
  if (!inBounds(ix, iy)) return true;
  return occupied_[static_cast<std::size_t>(iy) * width() + ix] != 0;
}

float OccupancyMap::distance(int ix, int iy) const {
  if (!inBounds(ix, iy)) return 0.0f;
  return distance_m_[static_cast<std::size_t>(iy) * width() + ix];
}

double OccupancyMap::distanceAt(double x, double y) const {
  double cx = (x - grid_.origin.x) / grid_.resolution_m - 0.5;
  double cy = (y - grid_.origin.y) / grid_.resolution_m - 0.5;
  if (cx < -0.5 || cy < -0.5 || cx > width() - 0.5 || cy > height() - 0.5) return 0.0;
  return bilinear(distance_m_, width(), height(), cx, cy);
}

}  // namespace evb::planning
