// PNG renderings the API serves that no run publishes itself (the occupancy map).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "server/api/api.h"

namespace evb::server {

std::string occupancyPng(const sim::OccupancyGrid& grid) {
  if (grid.width <= 0 || grid.height <= 0 ||
      grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height) {
    throw std::invalid_argument("occupancy grid of " + std::to_string(grid.width) + " x " +
                                std::to_string(grid.height) + " cells has " +
                                std::to_string(grid.cells.size()) + " values");
  }
  cv::Mat image(grid.height, grid.width, CV_8UC1);
  for (int iy = 0; iy < grid.height; ++iy) {
    // Grid rows go along +y from the bottom; image rows go down: flip.
    unsigned char* row = image.ptr<unsigned char>(grid.height - 1 - iy);
    for (int ix = 0; ix < grid.width; ++ix) {
      const int value = grid.at(ix, iy);
      row[ix] =
          value < 0 ? 128 : static_cast<unsigned char>(255 - 255 * std::min(value, 100) / 100);
    }
  }
  std::vector<unsigned char> png;
  cv::imencode(".png", image, png);
  return std::string(png.begin(), png.end());
}

}  // namespace evb::server
