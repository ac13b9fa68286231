// PNG export of RGB-D frames and maps: RGB is lossless, depth is 16-bit millimetres, maps use the
// map_server grey levels.
#include <gtest/gtest.h>

#include "sim/image_io.h"

namespace evb::sim {
namespace {

RgbdFrame smallFrame() {
  RgbdFrame frame;
  frame.intrinsics.width = 7;
  frame.intrinsics.height = 5;
  for (int i = 0; i < 35; ++i) {
    frame.rgb.push_back(static_cast<std::uint8_t>(i * 7));
    frame.rgb.push_back(static_cast<std::uint8_t>(255 - i));
    frame.rgb.push_back(static_cast<std::uint8_t>(i % 2 ? 0 : 200));
    frame.depth_m.push_back(i == 3 ? 0.f : 0.2f + 0.2713f * i);
  }
  frame.depth_m[4] = 80.f;  // beyond 65.535 m: clamps
  return frame;
}

TEST(SensorsImageIoTest, RgbPngRoundTripsExactly) {
  const RgbdFrame frame = smallFrame();
  const std::vector<std::uint8_t> png = encodeRgbPng(frame);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  const DecodedImage image = decodePng(png);
  EXPECT_EQ(image.width, 7);
  EXPECT_EQ(image.height, 5);
  EXPECT_EQ(image.channels, 3);
  EXPECT_EQ(image.data8, frame.rgb);
}

TEST(SensorsImageIoTest, DepthPngIsSixteenBitMillimetres) {
  const RgbdFrame frame = smallFrame();
  const DecodedImage image = decodePng(encodeDepthPng(frame));
  EXPECT_EQ(image.bit_depth, 16);
  EXPECT_EQ(image.channels, 1);
  EXPECT_EQ(image.data16[0], 200);
  EXPECT_EQ(image.data16[3], 0);
  EXPECT_EQ(image.data16[4], 65535);
  int w = 0, h = 0;
  const std::vector<float> depth = decodeDepthPng(encodeDepthPng(frame), &w, &h);
  EXPECT_EQ(w, 7);
  EXPECT_EQ(h, 5);
  for (int i = 5; i < 35; ++i)
    EXPECT_NEAR(depth[i], frame.depth_m[i], 0.00051) << i;  // rounded to mm
}

TEST(SensorsImageIoTest, OccupancyPngUsesMapServerGreysTopRowHighestY) {
  OccupancyGrid grid;
  grid.width = 3;
  grid.height = 2;
  grid.cells = {0, 100, -1, 100, 0, 0};  // bottom row first
  const DecodedImage image = decodePng(encodeOccupancyPng(grid));
  EXPECT_EQ(image.data8, (std::vector<std::uint8_t>{0, 254, 254, 254, 0, 205}));
}

TEST(SensorsImageIoTest, MalformedInputIsRejected) {
  EXPECT_THROW(decodePng({1, 2, 3}), std::runtime_error);
  RgbdFrame frame = smallFrame();
  frame.rgb.pop_back();
  EXPECT_THROW(encodeRgbPng(frame), std::invalid_argument);
}

}  // namespace
}  // namespace evb::sim
