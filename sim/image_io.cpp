// PNG encoding and decoding with OpenCV imgcodecs (BGR <-> RGB handled here).
#include "sim/image_io.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace evb::sim {
namespace {

void checkFrame(const RgbdFrame& frame, std::size_t per_pixel, std::size_t size, const char* what) {
  const std::size_t pixels =
      static_cast<std::size_t>(frame.intrinsics.width) * frame.intrinsics.height;
  if (frame.intrinsics.width <= 0 || frame.intrinsics.height <= 0 || size != pixels * per_pixel) {
    throw std::invalid_argument(std::string("image_io: the frame's ") + what +
                                " buffer does not match its intrinsics' width * height");
  }
}

std::vector<std::uint8_t> encode(const cv::Mat& image) {
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".png", image, out)) throw std::runtime_error("image_io: PNG encoding failed");
  return out;
}

}  // namespace

std::vector<std::uint8_t> encodeRgbPng(const RgbdFrame& frame) {
  checkFrame(frame, 3, frame.rgb.size(), "rgb");
  const cv::Mat rgb(frame.intrinsics.height, frame.intrinsics.width, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return encode(bgr);
}

std::vector<std::uint8_t> encodeDepthPng(const RgbdFrame& frame) {
  checkFrame(frame, 1, frame.depth_m.size(), "depth");
  cv::Mat mm(frame.intrinsics.height, frame.intrinsics.width, CV_16UC1);
  auto* out = mm.ptr<std::uint16_t>(0);
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i) {
    const float z = frame.depth_m[i];
    out[i] = z > 0.f && std::isfinite(z)
                 ? static_cast<std::uint16_t>(std::min(65535.f, std::round(z * 1000.f)))
                 : 0;
  }
  return encode(mm);
}

std::vector<std::uint8_t> encodeOccupancyPng(const OccupancyGrid& grid) {
  if (grid.width <= 0 || grid.height <= 0 ||
      grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height) {
    throw std::invalid_argument("image_io: the grid's cells do not match width * height");
  }
  cv::Mat image(grid.height, grid.width, CV_8UC1);
  for (int row = 0; row < grid.height; ++row) {
    for (int ix = 0; ix < grid.width; ++ix) {
      const int v = grid.at(ix, grid.height - 1 - row);
      image.at<std::uint8_t>(row, ix) = v >= 65 ? 0 : (v >= 0 && v <= 19) ? 254 : 205;
    }
  }
  return encode(image);
}

DecodedImage decodePng(const std::vector<std::uint8_t>& bytes) {
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1,
                    const_cast<std::uint8_t*>(bytes.data()));
  cv::Mat image = bytes.empty() ? cv::Mat() : cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw std::runtime_error("image_io: the bytes are not a decodable image");
  if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2RGB);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2RGBA);
  DecodedImage out;
  out.width = image.cols;
  out.height = image.rows;
  out.channels = image.channels();
  const std::size_t samples = static_cast<std::size_t>(image.total()) * image.channels();
  if (image.depth() == CV_16U) {
    out.bit_depth = 16;
    out.data16.assign(image.ptr<std::uint16_t>(0), image.ptr<std::uint16_t>(0) + samples);
  } else if (image.depth() == CV_8U) {
    out.data8.assign(image.ptr<std::uint8_t>(0), image.ptr<std::uint8_t>(0) + samples);
  } else {
    throw std::runtime_error("image_io: only 8- and 16-bit images are supported");
  }
  return out;
}

std::vector<float> decodeDepthPng(const std::vector<std::uint8_t>& bytes, int* width, int* height) {
  const DecodedImage image = decodePng(bytes);
  if (image.bit_depth != 16 || image.channels != 1) {
    throw std::runtime_error("image_io: a depth PNG must be 16-bit greyscale");
  }
  std::vector<float> depth(image.data16.size());
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = image.data16[i] * 0.001f;
  if (width) *width = image.width;
  if (height) *height = image.height;
  return depth;
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error(path + ": cannot write the file");
}

}  // namespace evb::sim
