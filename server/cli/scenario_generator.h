// Random but valid workstation layouts (`evbsort scenario generate`, `--scenario gen:S`): a tray of
// any size the robot can serve, parts at any yaw, bins anywhere around the table, written without
// view points or base poses so that the robot computes them (planning/cell_poses.h).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "sim/part_catalog.h"
#include "sim/robot_model.h"

namespace evb::server {

/// Bad generator input (an option out of range, text that does not parse) or a layout that
/// cannot be made ("more parts than fit"); the message names the option and what did not fit.
struct GeneratorError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Parts per class, in the order of sim::kAllPartClasses (cover_plate_a, cover_plate_b,
/// battery_module, l_bracket).
using PartCounts = std::array<int, 4>;

/// The trays and part counts the generator accepts (docs/scenario.md, "Generated layouts", where
/// `evbsort scenario limits` shows how the planners bound them). Width: the camera covers 1.31 m
/// of floor from the two long sides (1.35 m outside), less 5 cm so that the two bands overlap;
/// under 0.85 m the 1 m wide KR500s stand out past the long sides and leave the base no view of
/// the tray's ends. Length: what a battery pack is, the planners serve 0.5 .. 3.5 m.
struct GeneratorLimits {
  double min_length_m = 0.8;
  double max_length_m = 3.0;
  double min_width_m = 0.85;
  double max_width_m = 1.30;
  int max_parts = 40;
};
inline constexpr GeneratorLimits kGeneratorLimits{};

/// What to generate; everything not given is drawn from the seed.
struct GeneratorOptions {
  std::uint64_t seed = 1;
  std::optional<Eigen::Vector2d> tray_size_m;  // outer length (x) and width (y), walls included
  std::optional<PartCounts> counts;            // exact counts; drawn counts shrink to what fits
  bool obstacles = false;                      // case B's obstacle policy
};

/// How a layout was made, for the figures of docs/scenario.md.
struct GeneratorStats {
  int bin_layouts = 0;    // bin arrangements drawn until the robot could serve one
  int part_draws = 0;     // part poses drawn
  int reach_checks = 0;   // runs of the robot's reach check over all parts placed so far
  int parts_dropped = 0;  // drawn-count parts that did not fit (never with explicit counts)
  double wall_time_s = 0.0;
};

/// What the robot's planners make of a bare cell (no bins, no parts) around a tray of one size.
struct TrayCheck {
  std::string problem;         // the planners' ScenarioError; "" when the robot serves the tray
  int view_points = 0;         // computed, both sides
  int candidates = 0;          // candidate base poses, both sides
  double band_depth_m = 0.0;   // the least depth (along y) of tray floor one view point sees
  double view_length_m = 0.0;  // the length (along x) one view point sees
};

/// Makes scenario files. Holds the robot and the part catalogue of a project (loaded once), so
/// that many layouts cost one load. generate() is a function of the options alone: the same seed
/// gives the same JSON, byte for byte.
class ScenarioGenerator {
 public:
  /// Loads assets/robot/kmr_iiwa.json and assets/parts/catalog.json under source_root.
  explicit ScenarioGenerator(const std::string& source_root);

  /// A complete scenario file (name "gen_<seed>") without view_points, look_at_table_rad,
  /// candidate_base_poses or place_pose. Every part is whole in one view point's footprint and
  /// graspable, as planning::checkPartsReachable checks. Throws GeneratorError.
  nlohmann::ordered_json generate(const GeneratorOptions& options,
                                  GeneratorStats* stats = nullptr) const;

  /// The cell around a tray of outer size `size` (any size, the limits unchecked), as generate()
  /// builds it, asked of planning::completeCellPoses: how the limits are found.
  TrayCheck checkTray(const Eigen::Vector2d& size) const;

 private:
  std::string source_root_;
  std::string assets_dir_;
  sim::RobotModel robot_;
  sim::PartCatalog catalog_;
};

/// One call of ScenarioGenerator(source_root).generate(options).
nlohmann::ordered_json generateScenario(const GeneratorOptions& options,
                                        const std::string& source_root);

/// "2.2x1.2" -> (2.2, 1.2), checked against kGeneratorLimits; GeneratorError naming --tray.
Eigen::Vector2d parseTraySize(const std::string& text);
/// "5,3,8,7" -> counts per class, each 0..max_parts and 1..max_parts in all; GeneratorError
/// naming --counts.
PartCounts parseCounts(const std::string& text);

/// The seed of a generated layout's name: "gen:17" -> 17; nullopt for any name not starting with
/// "gen:"; GeneratorError for "gen:" followed by anything but a whole number.
std::optional<std::uint64_t> generatedLayoutSeed(const std::string& name);

/// DIR/gen_<seed>.json, absolute: where writeGeneratedScenario puts the layout of `seed`.
std::string generatedScenarioPath(std::uint64_t seed, const std::string& dir);

/// Writes the layout of `seed` to DIR/gen_<seed>.json (creating DIR) and returns its absolute path.
/// A file already there that holds another layout (written by another version of the generator)
/// is replaced if `replace_other`; else it is kept, and `*kept_other` set, so that a resumed
/// campaign runs its remaining trials on the layout its ended trials ran on.
std::string writeGeneratedScenario(const ScenarioGenerator& generator, std::uint64_t seed,
                                   const std::string& dir, bool replace_other,
                                   bool* kept_other = nullptr);
/// The same with a generator of its own for the project at source_root.
std::string writeGeneratedScenario(std::uint64_t seed, const std::string& dir,
                                   const std::string& source_root, bool replace_other,
                                   bool* kept_other = nullptr);

/// What a command loads for a --scenario value: for gen:S the layout written to a folder of the
/// system's temporary directory (replaced when this build generates it differently), else the
/// value unchanged (a shipped name or a path).
std::string scenarioFileFor(const std::string& name_or_path, const std::string& source_root);

}  // namespace evb::server
