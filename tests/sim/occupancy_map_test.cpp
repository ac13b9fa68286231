// OccupancyMapBuilder on the hand-built workstation: table, KR500s, bins and walls occupied, aisles
// free, exact footprints on the 0.05 m grid, thin walls caught, unreachable space unknown.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/occupancy_map_builder.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::sim {
namespace {

int valueAt(const OccupancyGrid& grid, double x, double y) {
  const int ix = static_cast<int>(std::floor((x - grid.origin.x) / grid.resolution_m));
  const int iy = static_cast<int>(std::floor((y - grid.origin.y) / grid.resolution_m));
  EXPECT_TRUE(ix >= 0 && iy >= 0 && ix < grid.width && iy < grid.height) << x << ", " << y;
  return grid.at(ix, iy);
}

int occupiedIn(const OccupancyGrid& grid, double x0, double y0, double x1, double y1) {
  int count = 0;
  for (int iy = 0; iy < grid.height; ++iy) {
    for (int ix = 0; ix < grid.width; ++ix) {
      const double x = grid.origin.x + (ix + 0.5) * grid.resolution_m;
      const double y = grid.origin.y + (iy + 0.5) * grid.resolution_m;
      if (x > x0 && x < x1 && y > y0 && y < y1 && grid.at(ix, iy) == 100) ++count;
    }
  }
  return count;
}

class OccupancyMapTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    OccupancyMapOptions options;
    options.reachable_from = Eigen::Vector2d(0.0, -2.5);
    grid_ =
        new OccupancyGrid(OccupancyMapBuilder(options).build(testing::workstationScene(layout_)));
  }
  static void TearDownTestSuite() { delete grid_; }
  static inline testing::TestLayout layout_;
  static inline OccupancyGrid* grid_ = nullptr;
};

TEST_F(OccupancyMapTest, GridCoversTheWorkstationAtFiveCentimetres) {
  const OccupancyGrid& g = *grid_;
  EXPECT_EQ(g.resolution_m, 0.05);
  EXPECT_EQ(g.origin.yaw, 0.0);
  EXPECT_LE(g.origin.x, -layout_.wall_x - layout_.wall_thickness);
  EXPECT_GE(g.origin.x + g.width * g.resolution_m, layout_.wall_x + layout_.wall_thickness);
  EXPECT_EQ(g.cells.size(), static_cast<std::size_t>(g.width) * g.height);
}

TEST_F(OccupancyMapTest, TableKr500sBinsAndWallsAreOccupied) {
  const OccupancyGrid& g = *grid_;
  EXPECT_EQ(valueAt(g, 0.0, 0.0), 100);     // table centre
  EXPECT_EQ(valueAt(g, 0.78, -0.58), 100);  // table corner
  EXPECT_EQ(valueAt(g, 1.55, 0.0), 100);    // KR500 east
  EXPECT_EQ(valueAt(g, -1.1, 0.45), 100);   // KR500 west, near a corner
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const double cx = sx * layout_.bin_center_x, cy = sy * layout_.bin_center_y;
      // Every cell along each 0.02 m bin wall is occupied (thinner than a cell).
      for (double y = cy - 0.19; y <= cy + 0.19; y += 0.02) {
        EXPECT_EQ(valueAt(g, cx + layout_.bin_half_x - 0.01, y), 100) << cx << ", " << y;
        EXPECT_EQ(valueAt(g, cx - layout_.bin_half_x + 0.01, y), 100) << cx << ", " << y;
      }
      for (double x = cx - 0.29; x <= cx + 0.29; x += 0.02) {
        EXPECT_EQ(valueAt(g, x, cy + layout_.bin_half_y - 0.01), 100) << x << ", " << cy;
      }
    }
  }
  EXPECT_EQ(valueAt(g, layout_.wall_x + 0.05, 0.0), 100);
  EXPECT_EQ(valueAt(g, -layout_.wall_x - 0.05, 1.0), 100);
  EXPECT_EQ(valueAt(g, 2.0, layout_.wall_y + 0.05), 100);
  EXPECT_EQ(valueAt(g, -3.0, -layout_.wall_y - 0.05), 100);
}

TEST_F(OccupancyMapTest, FootprintsAreExactOnTheGrid) {
  // The table (1.6 x 1.2 m) is 32 x 24 cells, no more, no fewer; a KR500 20 x 20.
  EXPECT_EQ(occupiedIn(*grid_, -0.9, -0.7, 0.9, 0.7), 32 * 24);
  EXPECT_EQ(occupiedIn(*grid_, 0.95, -0.6, 2.15, 0.6), 20 * 20);
}

TEST_F(OccupancyMapTest, AislesAreFreeAndUnreachableSpaceUnknown) {
  const OccupancyGrid& g = *grid_;
  // The aisles around the table, between table and KR500s' sides, towards the walls.
  for (double x = -3.0; x <= 3.0; x += 0.25) {
    EXPECT_EQ(valueAt(g, x, -1.2), 0) << x;
    EXPECT_EQ(valueAt(g, x, 1.2), 0) << x;
    EXPECT_EQ(valueAt(g, x, -3.0), 0) << x;
  }
  EXPECT_EQ(valueAt(g, 0.0, -0.65), 0);                  // one cell off the table edge
  EXPECT_EQ(valueAt(g, 0.9, 0.0), 0);                    // between the table and the KR500
  EXPECT_EQ(valueAt(g, 3.0, 0.0), 0);                    // behind the KR500
  EXPECT_EQ(valueAt(g, 1.6, 1.9), -1);                   // inside a bin (walled in)
  EXPECT_EQ(valueAt(g, layout_.wall_x + 0.3, 0.0), -1);  // outside the enclosure
  // Parts and the robot are not in the static map.
  EXPECT_EQ(valueAt(g, 0.0, -1.025), 0);
}

TEST(OccupancyMapBuilderTest, TouchingAndOverlappingBoxesStayOneSolid) {
  testing::TestSceneBuilder b;
  SceneBody& body = b.add("blocks", BodyKind::kStatic, Eigen::Isometry3d::Identity());
  // Three boxes: two touching along x = 0, one overlapping both; a floor slab under them.
  body.shapes.push_back(testing::boxShape({-0.5, 0, 0.5}, {1.0, 1.0, 1.0}, {}));
  body.shapes.push_back(testing::boxShape({0.5, 0, 0.5}, {1.0, 1.0, 1.0}, {}));
  body.shapes.push_back(testing::boxShape({0.0, 0.3, 0.2}, {0.6, 1.0, 0.4}, {}));
  body.shapes.push_back(testing::boxShape({0, 0, -0.05}, {4.0, 4.0, 0.1}, {}));
  OccupancyMapOptions options;
  options.bounds = Eigen::AlignedBox2d(Eigen::Vector2d(-2, -2), Eigen::Vector2d(2, 2));
  const OccupancyGrid g = OccupancyMapBuilder(options).build(b.build());
  EXPECT_EQ(g.width, 80);
  EXPECT_EQ(g.height, 80);
  // x in [-1, 1], y in [-0.5, 0.8]: 40 x 26 cells.
  EXPECT_EQ(occupiedIn(g, -2, -2, 2, 2), 40 * 20 + 12 * 6);
}

}  // namespace
}  // namespace evb::sim
