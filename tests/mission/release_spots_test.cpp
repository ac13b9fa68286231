// releaseSpots: the release grid over a bin floor (inside, apart, at most six, rotating).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "planning/part_geometry.h"
#include "server/mission/place_task.h"
#include "sim/scenario.h"

namespace evb::mission {
namespace {

// The room a release must leave between the part and the bin's inner wall, and between two parts
// released on neighbouring spots (m).
constexpr double kWallGapM = 0.02;
constexpr double kPartGapM = 0.02;

sim::BinSpec testBin() {
  sim::BinSpec bin;
  bin.id = "bin_test";
  bin.size_m = Eigen::Vector3d(0.6, 0.4, 0.5);
  bin.wall_thickness_m = 0.01;
  bin.floor_thickness_m = 0.01;
  return bin;
}

/// A part of one box with these half extents in x and y (2 cm high), its centre at (cx, cy) in O.
planning::PartGeometry boxPart(double hx, double hy, double cx = 0.0, double cy = 0.0) {
  planning::PartGeometry part;
  sim::Shape box;
  box.kind = sim::Shape::Kind::kBox;
  box.half_extents_m = Eigen::Vector3d(hx, hy, 0.01);
  box.X_BS.translation() = Eigen::Vector3d(cx, cy, 0.01);
  part.shapes_O.push_back(box);
  part.height_m = 0.02;
  return part;
}

bool same(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return (a - b).norm() < 1e-12; }

std::string str(const Eigen::Vector2d& p) {
  return "(" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ")";
}

/// Every spot keeps the box (at its centre offset) inside the inner floor with kWallGapM to spare.
void expectInsideWithGap(const std::vector<Eigen::Vector2d>& spots, const sim::BinSpec& bin,
                         double hx, double hy, double cx = 0.0, double cy = 0.0) {
  const double inner_half_x = 0.5 * bin.size_m.x() - bin.wall_thickness_m;
  const double inner_half_y = 0.5 * bin.size_m.y() - bin.wall_thickness_m;
  for (const Eigen::Vector2d& spot : spots) {
    SCOPED_TRACE("spot " + str(spot));
    EXPECT_LE(std::abs(spot.x() + cx) + hx + kWallGapM, inner_half_x + 1e-12);
    EXPECT_LE(std::abs(spot.y() + cy) + hy + kWallGapM, inner_half_y + 1e-12);
  }
}

/// No two spots put parts on or against each other: apart by a part's size and kPartGapM in x or
/// in y.
void expectApart(const std::vector<Eigen::Vector2d>& spots, double hx, double hy) {
  for (std::size_t i = 0; i < spots.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      SCOPED_TRACE("spots " + str(spots[j]) + " and " + str(spots[i]));
      const Eigen::Vector2d d = (spots[i] - spots[j]).cwiseAbs();
      EXPECT_TRUE(d.x() >= 2.0 * hx + kPartGapM - 1e-12 || d.y() >= 2.0 * hy + kPartGapM - 1e-12);
    }
  }
}

TEST(ReleaseSpots, EverySpotLiesInsideTheInnerFloorWithRoomToTheWall) {
  const sim::BinSpec bin = testBin();
  for (const auto& [hx, hy] : std::vector<std::pair<double, double>>{
           {0.1, 0.06}, {0.05, 0.04}, {0.15, 0.11}, {0.075, 0.03}, {0.2, 0.12}}) {
    SCOPED_TRACE("half extents " + std::to_string(hx) + " x " + std::to_string(hy));
    const std::vector<Eigen::Vector2d> spots = releaseSpots(bin, boxPart(hx, hy), 0);
    ASSERT_FALSE(spots.empty());
    expectInsideWithGap(spots, bin, hx, hy);
  }
}

TEST(ReleaseSpots, AnOffCentreBoxStaysInsideToo) {
  const sim::BinSpec bin = testBin();
  const double hx = 0.06, hy = 0.04, cx = 0.04, cy = -0.03;
  const std::vector<Eigen::Vector2d> spots = releaseSpots(bin, boxPart(hx, hy, cx, cy), 0);
  ASSERT_FALSE(spots.empty());
  expectInsideWithGap(spots, bin, hx, hy, cx, cy);
}

TEST(ReleaseSpots, SpotsAreDistinctAndFarEnoughApartForTheirParts) {
  const sim::BinSpec bin = testBin();
  for (const auto& [hx, hy] :
       std::vector<std::pair<double, double>>{{0.1, 0.06}, {0.05, 0.04}, {0.075, 0.03}}) {
    SCOPED_TRACE("half extents " + std::to_string(hx) + " x " + std::to_string(hy));
    const std::vector<Eigen::Vector2d> spots = releaseSpots(bin, boxPart(hx, hy), 0);
    ASSERT_GE(spots.size(), 2u);
    expectApart(spots, hx, hy);
  }
}

TEST(ReleaseSpots, AtMostSixSpotsEvenWhenMoreCellsFit) {
  const sim::BinSpec bin = testBin();
  // A 4 x 3 cm part: many cells fit on a 58 x 38 cm floor.
  const std::vector<Eigen::Vector2d> small = releaseSpots(bin, boxPart(0.02, 0.015), 0);
  EXPECT_EQ(small.size(), 6u);
  // A part that leaves room for only a few cells gets them all.
  const std::vector<Eigen::Vector2d> large = releaseSpots(bin, boxPart(0.1, 0.06), 0);
  EXPECT_GE(large.size(), 2u);
  EXPECT_LE(large.size(), 6u);
}

TEST(ReleaseSpots, APartTooLargeForTwoCellsGetsOneCentredSpot) {
  const sim::BinSpec bin = testBin();
  const std::vector<Eigen::Vector2d> spots = releaseSpots(bin, boxPart(0.2, 0.12), 0);
  ASSERT_EQ(spots.size(), 1u);
  EXPECT_NEAR(spots[0].x(), 0.0, 1e-12);
  EXPECT_NEAR(spots[0].y(), 0.0, 1e-12);
  // One cell: every release goes to it.
  EXPECT_TRUE(same(releaseSpots(bin, boxPart(0.2, 0.12), 3)[0], spots[0]));
}

TEST(ReleaseSpots, TheFirstSpotMovesOnByOneCellPerPartAlreadyPlaced) {
  const sim::BinSpec bin = testBin();
  // Fewer than six cells: the first call lists every cell, in grid order.
  const planning::PartGeometry part = boxPart(0.1, 0.06);
  const std::vector<Eigen::Vector2d> cells = releaseSpots(bin, part, 0);
  const int n = static_cast<int>(cells.size());
  ASSERT_GE(n, 2);
  ASSERT_LT(n, 6);
  for (int placed = 0; placed < 3 * n; ++placed) {
    SCOPED_TRACE("placed " + std::to_string(placed));
    const std::vector<Eigen::Vector2d> spots = releaseSpots(bin, part, placed);
    ASSERT_EQ(static_cast<int>(spots.size()), n);
    for (int k = 0; k < n; ++k) {
      EXPECT_TRUE(same(spots[k], cells[(placed + k) % n])) << "spot " << k;
    }
  }
}

TEST(ReleaseSpots, WithMoreCellsThanSpotsTheFirstSpotVisitsEveryCellAndWrapsAround) {
  const sim::BinSpec bin = testBin();
  const planning::PartGeometry part = boxPart(0.05, 0.04);  // 4 x 2 cells
  std::vector<Eigen::Vector2d> firsts;
  for (int placed = 0; placed < 40; ++placed) {
    const std::vector<Eigen::Vector2d> spots = releaseSpots(bin, part, placed);
    ASSERT_EQ(spots.size(), 6u);
    // The list is the next six cells: its k-th spot is the first spot after k more parts.
    const std::vector<Eigen::Vector2d> next = releaseSpots(bin, part, placed + 1);
    for (int k = 0; k + 1 < 6; ++k) EXPECT_TRUE(same(spots[k + 1], next[k]));
    firsts.push_back(spots[0]);
  }
  // The first spots cycle with the number of cells: all distinct within one period.
  int period = 0;
  for (int p = 1; p < static_cast<int>(firsts.size()); ++p) {
    if (same(firsts[p], firsts[0])) {
      period = p;
      break;
    }
  }
  ASSERT_GT(period, 6) << "more cells than the six spots";
  for (int i = 0; i < period; ++i) {
    for (int j = 0; j < i; ++j) EXPECT_FALSE(same(firsts[i], firsts[j])) << i << " " << j;
  }
  for (int i = period; i < static_cast<int>(firsts.size()); ++i) {
    EXPECT_TRUE(same(firsts[i], firsts[i - period])) << i;
  }
  expectInsideWithGap(firsts, bin, 0.05, 0.04);
  expectApart(std::vector<Eigen::Vector2d>(firsts.begin(), firsts.begin() + period), 0.05, 0.04);
}

}  // namespace
}  // namespace evb::mission
