// map_server PGM + YAML: a built map round-trips unchanged; thresholds, negate and modes follow
// map_server; malformed YAML and PGM give errors naming the file and the line.
#include "sim/occupancy_map_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/occupancy_map_builder.h"
#include "tests/sim/sensors_test_scene.h"

namespace evb::sim {
namespace {

std::filesystem::path tempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("evb_map_io_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(OccupancyMapIoTest, BuiltMapRoundTripsThroughPgmAndYamlUnchanged) {
  OccupancyMapOptions options;
  options.reachable_from = Eigen::Vector2d(0.0, -2.5);
  const OccupancyGrid grid = OccupancyMapBuilder(options).build(testing::workstationScene());
  ASSERT_GT(std::count(grid.cells.begin(), grid.cells.end(), -1), 0);  // all three values occur
  const auto dir = tempDir("roundtrip");
  const std::string yaml = (dir / "map.yaml").string();
  saveOccupancyMap(grid, yaml);
  EXPECT_TRUE(std::filesystem::exists(dir / "map.pgm"));
  const OccupancyGrid loaded = loadOccupancyMap(yaml);
  EXPECT_EQ(loaded.width, grid.width);
  EXPECT_EQ(loaded.height, grid.height);
  EXPECT_EQ(loaded.resolution_m, grid.resolution_m);
  EXPECT_EQ(loaded.origin.x, grid.origin.x);
  EXPECT_EQ(loaded.origin.y, grid.origin.y);
  EXPECT_EQ(loaded.origin.yaw, 0.0);
  EXPECT_EQ(loaded.cells, grid.cells);
  std::filesystem::remove_all(dir);
}

TEST(OccupancyMapIoTest, ReadsMapServerConventions) {
  // 3 x 2 image, top row first: thresholds on (255 - p) / 255 with occupied 0.65, free 0.196.
  const std::string pgm = std::string("P5\n# comment\n3 2\n255\n") + '\xfe' + '\x00' + '\xcd' +
                          '\x80' + '\x10' + '\xff';
  MapYaml meta = parseMapYaml("image: m.pgm\nresolution: 0.1\norigin: [1.5, -2, 0.0]\n", "m.yaml");
  OccupancyGrid g = decodeMapPgm(pgm, meta, "m.pgm");
  EXPECT_EQ(g.origin.x, 1.5);
  EXPECT_EQ(g.origin.y, -2.0);
  // Bottom row (iy = 0) is the image's last row: 0x80 -> occ 0.498 unknown, 0x10 -> 0.94 occupied.
  EXPECT_EQ(g.at(0, 0), -1);
  EXPECT_EQ(g.at(1, 0), 100);
  EXPECT_EQ(g.at(2, 0), 0);
  EXPECT_EQ(g.at(0, 1), 0);
  EXPECT_EQ(g.at(1, 1), 100);
  EXPECT_EQ(g.at(2, 1), -1);  // 205: occ 0.19608 > free_thresh 0.196
  meta.negate = true;
  g = decodeMapPgm(pgm, meta, "m.pgm");
  EXPECT_EQ(g.at(0, 1), 100);
  EXPECT_EQ(g.at(1, 1), 0);
  meta.negate = false;
  meta.mode = "scale";
  g = decodeMapPgm(pgm, meta, "m.pgm");
  EXPECT_EQ(g.at(0, 0),
            static_cast<int>(std::lround(99.0 * (127.0 / 255 - 0.196) / (0.65 - 0.196))));
  // ASCII PGM (P2) decodes like P5.
  const OccupancyGrid ascii = decodeMapPgm(
      "P2 3 2 255\n254 0 205\n128 16 255\n",
      parseMapYaml("image: a\nresolution: 0.1\norigin: [1.5, -2, 0]", "a.yaml"), "a.pgm");
  EXPECT_EQ(
      ascii.cells,
      decodeMapPgm(pgm, parseMapYaml("image: a\nresolution: 0.1\norigin: [1.5, -2, 0]", "a.yaml"),
                   "m.pgm")
          .cells);
}

TEST(OccupancyMapIoTest, MalformedYamlNamesFileLineAndExpectation) {
  EXPECT_EQ(errorOf([] { parseMapYaml("image: m.pgm\norigin: [0, 0, 0]\n", "map.yaml"); }),
            "map.yaml: /: missing required key 'resolution'");
  EXPECT_EQ(errorOf([] {
              parseMapYaml("# map\nimage: m.pgm\nresolution: fine\norigin: [0, 0, 0]\n",
                           "map.yaml");
            }),
            "map.yaml: line 3: expected a positive number (metres per cell) for 'resolution', got "
            "'fine'");
  EXPECT_NE(errorOf([] {
              parseMapYaml("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", "x.yaml");
            }).find("x.yaml: line 3: expected three numbers [x, y, yaw] in 'origin', got 2"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              parseMapYaml("image m.pgm\n", "x.yaml");
            }).find("x.yaml: line 1: expected 'key: value'"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              parseMapYaml("image: m.pgm\nresolution: 0.05\norigin: [0,0,0]\nmode: fancy\n",
                           "x.yaml");
            }).find("line 4: expected 'trinary', 'scale' or 'raw'"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              parseMapYaml("image: m.pgm\nresolution: 0.05\nresolution: 0.1\norigin: [0,0,0]\n",
                           "x.yaml");
            }).find("line 3: duplicate key 'resolution'"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              parseMapYaml("image: m.pgm\nresolution: 0.05\norigin: [0,0,0]\nfree_thresh: 0.9\n",
                           "x.yaml");
            }).find("expected free_thresh < occupied_thresh"),
            std::string::npos);
}

TEST(OccupancyMapIoTest, MalformedPgmNamesFileAndProblem) {
  const MapYaml meta = parseMapYaml("image: m.pgm\nresolution: 0.05\norigin: [0,0,0]\n", "m.yaml");
  EXPECT_EQ(errorOf([&] { decodeMapPgm("P6\n2 2\n255\n0000", meta, "m.pgm"); }),
            "m.pgm: header: expected a PGM image (magic P5 or P2), got 'P6'");
  EXPECT_EQ(errorOf([&] { decodeMapPgm("P5\n2 2\n255\nabc", meta, "m.pgm"); }),
            "m.pgm: pixel data: truncated: expected 4 bytes, got 3");
  EXPECT_NE(
      errorOf([&] {
        decodeMapPgm("P5\n2 2\n65535\n", meta, "m.pgm");
      }).find("m.pgm: header: expected the maximum value (8-bit PGM) in [1, 255], got '65535'"),
      std::string::npos);
  EXPECT_NE(
      errorOf([&] { decodeMapPgm("P5\n2", meta, "m.pgm"); }).find("truncated: expected the height"),
      std::string::npos);
  // Loading names the missing image file.
  const auto dir = tempDir("missing");
  writeText(dir / "map.yaml", "image: nowhere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
  EXPECT_NE(errorOf([&] {
              loadOccupancyMap((dir / "map.yaml").string());
            }).find("nowhere.pgm: /: cannot open"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace evb::sim
