// ROS map_server format for sim::OccupancyGrid: a PGM image plus a YAML file (image, resolution,
// origin, negate, occupied_thresh, free_thresh, mode). The YAML subset is parsed here (no YAML
// library in the stack); every problem is a ScenarioError naming the file and line.
#pragma once

#include <string>
#include <string_view>

#include "sim/scenario_error.h"
#include "sim/types.h"

namespace evb::sim {

/// The fields of a map_server YAML file.
struct MapYaml {
  std::string image;  // as written (relative to the YAML file's folder unless absolute)
  double resolution_m = 0.05;
  Pose2 origin;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";  // trinary | scale | raw
};

/// Parses map_server YAML text (`file` names it in errors: "map.yaml: line 3: ...").
/// Required: image, resolution, origin; unknown keys are ignored as map_server does.
MapYaml parseMapYaml(std::string_view text, const std::string& file);
/// Writes the YAML text for `meta` (numbers with full precision).
std::string formatMapYaml(const MapYaml& meta);

/// Encodes the grid as a binary PGM (P5) the way map_saver does: occupied (>= 65) 0, free
/// (<= 19) 254, everything else 205; the top image row is the grid's highest row.
std::string encodeMapPgm(const OccupancyGrid& grid);
/// Decodes a P5 or P2 PGM (8-bit) with the thresholds and mode of `meta` into a grid.
OccupancyGrid decodeMapPgm(std::string_view bytes, const MapYaml& meta, const std::string& file);

/// Writes `yaml_path` and the image beside it (same stem, .pgm). The origin yaw must be 0.
void saveOccupancyMap(const OccupancyGrid& grid, const std::string& yaml_path);
/// Reads a map_server map (the YAML and the image it names).
OccupancyGrid loadOccupancyMap(const std::string& yaml_path);

}  // namespace evb::sim
