// PNG export (and decoding for the server and tests) of camera frames and maps, with OpenCV.
// 8-bit sRGB colour, 16-bit depth in millimetres (0 = invalid), map_server grey levels for maps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::sim {

/// A decoded image: row-major, top-left first, `channels` interleaved samples per pixel (RGB
/// order).
struct DecodedImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  int bit_depth = 8;                  // 8 or 16
  std::vector<std::uint8_t> data8;    // bit_depth 8
  std::vector<std::uint16_t> data16;  // bit_depth 16
};

/// PNG of the frame's RGB image.
std::vector<std::uint8_t> encodeRgbPng(const RgbdFrame& frame);
/// 16-bit greyscale PNG of the depth image in millimetres (rounded, clamped to 65535; 0 invalid).
std::vector<std::uint8_t> encodeDepthPng(const RgbdFrame& frame);
/// 8-bit greyscale PNG of a grid, top row = highest y: free 254, occupied 0, unknown 205.
std::vector<std::uint8_t> encodeOccupancyPng(const OccupancyGrid& grid);

/// Decodes PNG bytes (8 or 16 bit, grey or colour; colour comes back as RGB).
/// Throws std::runtime_error if the bytes are not an image.
DecodedImage decodePng(const std::vector<std::uint8_t>& bytes);
/// Depth in metres from a 16-bit millimetre PNG as written by encodeDepthPng.
std::vector<float> decodeDepthPng(const std::vector<std::uint8_t>& bytes, int* width = nullptr,
                                  int* height = nullptr);

/// Writes bytes to a file; throws std::runtime_error naming the file on failure.
void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes);

}  // namespace evb::sim
