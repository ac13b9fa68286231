// Random workstation layouts (scenario_generator.h): the cell is built around a tray of the drawn
// size, the robot's poses are computed for it (planning/cell_poses.h), and parts are then drawn
// one at a time and kept only where the robot's camera sees them whole and its arm grasps them.
#include "server/cli/scenario_generator.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <vector>

#include "planning/cell_poses.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

// The workstation around the tray, as the shipped layouts build it (docs/scenario.md).
constexpr double kKr500Gap_m = 0.25;  // from the table's short end to the KR500's block
constexpr double kKr500Side_m = 1.0;
constexpr double kKr500Height_m = 2.0;
constexpr double kFloorTop_m = 0.55;
constexpr double kTrayWall_m = 0.02;
const Eigen::Vector3d kBinSize_m(0.7, 0.5, 0.5);
// Free floor kept between the table block (table and KR500s), the bins and the walls, so that the
// base (0.63 m wide) drives between any two of them; a bin stands either near a wall (a gap the
// base cannot enter) or this far from it. The gap leaves room for a part carried over the bin
// (planning/cell_poses.cpp refuses a place pose whose carried part would reach a wall).
constexpr double kCorridor_m = 1.0;
constexpr double kWallGapMin_m = 0.45;
constexpr double kWallGapMax_m = 0.60;
// The walls beyond the table block: room for a corridor, a bin and a corridor behind it on free
// standing bins, drawn per wall so that the cell is not symmetric.
constexpr double kWallBeyondMin_m = 2.5;
constexpr double kWallBeyondMax_m = 3.4;
// The start pose: clear of everything, away from the table as the shipped layouts' (>= 3 m).
constexpr double kStartClearance_m = 0.3;
constexpr double kStartFromTable_m = 3.0;
// Parts: the loader refuses footprints closer than 5 mm; checkPartsReachable wants each part 1 cm
// inside one camera footprint. The margins on top keep rounded poses clear of both thresholds.
constexpr double kPartSeparation_m = 0.005 + 1e-4;
constexpr double kPartWallMargin_m = 0.005;
constexpr double kViewMargin_m = 0.01 + 1e-4;
constexpr double kAxisAlignedShare = 0.25;  // parts drawn at a multiple of 90 deg
constexpr double kMaxFill = 0.4;            // of the inner floor, for drawn counts
// Bounds of the rejection sampling: draws per part (a new yaw every kDrawsPerYaw), per bin, per
// start pose; bin arrangements; whole placements of explicit counts.
constexpr int kDrawsPerPart = 300;
constexpr int kDrawsPerYaw = 25;
constexpr int kDrawsPerBin = 400;
constexpr int kBinLayouts = 30;
constexpr int kStartDraws = 4000;
constexpr int kPlacementRounds = 3;
constexpr int kAttempts = 3;  // collection_order n_attempts, as the shipped files

// Uniform draws from the seeded engine, computed here rather than with <random>'s distributions
// (whose results differ between standard libraries) so that a seed names one layout everywhere.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : engine_(seed) {}
  double unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  int integer(int lo, int hi) {  // inclusive
    return std::min(hi, lo + static_cast<int>(unit() * (hi - lo + 1)));
  }
  bool chance(double p) { return unit() < p; }
  template <typename T>
  void shuffle(std::vector<T>& v) {
    for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
      std::swap(v[static_cast<std::size_t>(i)], v[static_cast<std::size_t>(integer(0, i))]);
    }
  }

 private:
  std::mt19937_64 engine_;
};

// v to `decimals` decimal places, as the nearest double to that decimal (what reading the written
// number back gives).
double rounded(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

// An axis-aligned rectangle of the floor plan.
struct Box2 {
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  Eigen::Vector2d hi = Eigen::Vector2d::Zero();
  static Box2 around(const Eigen::Vector2d& centre, const Eigen::Vector2d& half) {
    return {centre - half, centre + half};
  }
};

// Euclidean distance between two axis-aligned rectangles (0 when they touch or overlap).
double distance(const Box2& a, const Box2& b) {
  const Eigen::Vector2d gap = (b.lo - a.hi).cwiseMax(a.lo - b.hi).cwiseMax(Eigen::Vector2d::Zero());
  return gap.norm();
}

// The gap between two convex polygons along the best of their edge normals (the test the loader
// applies to part footprints); negative when they overlap.
double separation(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  double best = -std::numeric_limits<double>::infinity();
  for (const auto* polygon : {&a, &b}) {
    const std::size_t n = polygon->size();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d edge = (*polygon)[(i + 1) % n] - (*polygon)[i];
      const Eigen::Vector2d normal = Eigen::Vector2d(-edge.y(), edge.x()).normalized();
      double a_lo = std::numeric_limits<double>::infinity(), a_hi = -a_lo;
      double b_lo = a_lo, b_hi = -a_lo;
      for (const Eigen::Vector2d& p : a) {
        a_lo = std::min(a_lo, normal.dot(p));
        a_hi = std::max(a_hi, normal.dot(p));
      }
      for (const Eigen::Vector2d& p : b) {
        b_lo = std::min(b_lo, normal.dot(p));
        b_hi = std::max(b_hi, normal.dot(p));
      }
      best = std::max(best, std::max(b_lo - a_hi, a_lo - b_hi));
    }
  }
  return best;
}

double footprintArea(const sim::PartClassSpec& spec) {
  const Eigen::Vector3d size = spec.bbox_max_O_m - spec.bbox_min_O_m;
  return size.x() * size.y();
}

sim::Rgb binColor(sim::PartClass c) {
  switch (c) {
    case sim::PartClass::kCoverPlateA:
      return {0.75, 0.75, 0.8};
    case sim::PartClass::kCoverPlateB:
      return {0.45, 0.62, 0.85};
    case sim::PartClass::kBatteryModule:
      return {0.25, 0.55, 0.3};
    case sim::PartClass::kLBracket:
      break;
  }
  return {0.8, 0.35, 0.3};
}

std::size_t classIndex(sim::PartClass c) { return static_cast<std::size_t>(c); }

std::string countsText(const PartCounts& placed, const PartCounts& wanted) {
  std::string out;
  for (sim::PartClass c : sim::kAllPartClasses) {
    if (wanted[classIndex(c)] == 0) continue;
    out += (out.empty() ? "" : ", ") + std::string(sim::toString(c)) + " " +
           std::to_string(placed[classIndex(c)]) + "/" + std::to_string(wanted[classIndex(c)]);
  }
  return out;
}

int total(const PartCounts& counts) {
  int n = 0;
  for (int c : counts) n += c;
  return n;
}

// ------------------------------------------------------------------------------ the layout

/// One generation: the draws, the cell as a sim::Scenario (what the planners check) and what it
/// took. The JSON is written from the scenario at the end.
class Layout {
 public:
  Layout(const GeneratorOptions& options, const sim::RobotModel& robot,
         const sim::PartCatalog& catalog, const std::string& assets_dir)
      : options_(options), robot_(robot), catalog_(catalog), draw_(options.seed) {
    // gen_S is the layout `--scenario gen:S` runs; a layout made with other options says which.
    s_.name = "gen_" + std::to_string(options.seed);
    if (options.tray_size_m) {
      s_.name +=
          "_tray" + fixed(options.tray_size_m->x(), 2) + "x" + fixed(options.tray_size_m->y(), 2);
    }
    if (options.counts) {
      s_.name += "_counts";
      for (std::size_t k = 0; k < 4; ++k) {
        s_.name += (k == 0 ? "" : "-") + std::to_string((*options.counts)[k]);
      }
    }
    if (options.obstacles) s_.name += "_obstacles";
    s_.source_path = s_.name;  // what errors of the planners name
    s_.assets_dir = assets_dir;
    s_.robot_file = robot.jsonPath();
    s_.catalog_file = catalog.sourcePath();
    s_.tree_file = (fs::path(assets_dir) / "trees" / "sort_battery.xml").string();
  }

  void build(GeneratorStats& stats) {
    buildCell();
    const PartCounts wanted = drawCounts();
    placeBins(wanted, stats);
    placeStart();
    placeParts(wanted, stats);
    finish(stats);
  }

  ordered_json json() const;

  // The bare cell around the tray (no bins, no parts), asked of the robot's planners.
  TrayCheck checkTray() {
    buildCell();
    TrayCheck out;
    try {
      planning::completeCellPoses(s_, robot_);
    } catch (const sim::ScenarioError& error) {
      out.problem = error.what();
      return out;
    }
    out.view_points = static_cast<int>(s_.view_points.size());
    out.candidates = static_cast<int>(s_.candidate_base_poses.size());
    out.band_depth_m = std::numeric_limits<double>::infinity();
    for (const planning::ViewFootprint& f : planning::viewFootprints(s_, robot_)) {
      const double inner = s_.tray.innerHalfSize().y();
      const double depth = std::min(f.max_W.y(), inner) - std::max(f.min_W.y(), -inner);
      out.band_depth_m = std::min(out.band_depth_m, depth);
      out.view_length_m = f.max_W.x() - f.min_W.x();
    }
    return out;
  }

 private:
  void buildCell();
  PartCounts drawCounts();
  std::optional<Box2> drawBin(const Eigen::Vector2d& half, const std::vector<Box2>& placed);
  void placeBins(const PartCounts& wanted, GeneratorStats& stats);
  void placeStart();
  void placeParts(const PartCounts& wanted, GeneratorStats& stats);
  bool placeAll(const std::vector<sim::PartClass>& order, bool exact, GeneratorStats& stats,
                std::string* why);
  std::optional<sim::PartSpec> drawPart(sim::PartClass c, const std::string& id, int replacing,
                                        GeneratorStats& stats);
  bool confirmReach(bool exact, GeneratorStats& stats, std::string* why);
  std::string noPose(const std::string& id) const;
  void finish(GeneratorStats& stats);

  Box2 workspace() const { return {s_.workspace_min_m, s_.workspace_max_m}; }
  std::string trayText() const {
    return fixed(s_.tray.outer_size_m.x(), 2) + " x " + fixed(s_.tray.outer_size_m.y(), 2) + " m";
  }

  const GeneratorOptions& options_;
  const sim::RobotModel& robot_;
  const sim::PartCatalog& catalog_;
  Draw draw_;
  sim::Scenario s_;
  std::vector<Box2> table_block_;  // the table and the two KR500s
  std::vector<planning::ViewFootprint> footprints_;
  PartCounts placed_{};
};

void Layout::buildCell() {
  Eigen::Vector2d size;
  if (options_.tray_size_m) {
    size = *options_.tray_size_m;
  } else {
    size.x() =
        rounded(draw_.uniform(kGeneratorLimits.min_length_m, kGeneratorLimits.max_length_m), 2);
    size.y() =
        rounded(draw_.uniform(kGeneratorLimits.min_width_m, kGeneratorLimits.max_width_m), 2);
  }
  sim::TraySpec& tray = s_.tray;
  tray.center_m = Eigen::Vector2d::Zero();
  tray.outer_size_m = size;
  tray.table_size_m = size;
  tray.floor_top_z_m = kFloorTop_m;
  tray.floor_thickness_m = 0.01;
  tray.wall_height_m = 0.05;
  tray.wall_thickness_m = kTrayWall_m;
  tray.tray_color = {0.3, 0.32, 0.36};
  tray.table_color = {0.55, 0.45, 0.35};

  // The KR500s block the short ends, kKr500Gap_m beyond them, whatever the tray's length.
  const double kr500_x = 0.5 * size.x() + kKr500Gap_m + 0.5 * kKr500Side_m;
  table_block_ = {Box2::around(Eigen::Vector2d::Zero(), 0.5 * size)};
  for (const auto& [name, sign] :
       {std::pair<const char*, double>{"kr500_left", -1.0}, {"kr500_right", 1.0}}) {
    sim::StaticBodySpec body;
    body.name = name;
    body.color = {0.95, 0.55, 0.05};
    body.boxes.push_back({Eigen::Vector3d(sign * kr500_x, 0.0, 0.5 * kKr500Height_m),
                          Eigen::Vector3d(kKr500Side_m, kKr500Side_m, kKr500Height_m), 0.0});
    s_.static_bodies.push_back(body);
    table_block_.push_back(Box2::around(Eigen::Vector2d(sign * kr500_x, 0.0),
                                        Eigen::Vector2d::Constant(0.5 * kKr500Side_m)));
  }
  const double block_x = kr500_x + 0.5 * kKr500Side_m;
  const double block_y = 0.5 * size.y();
  auto wall = [&](double block) {
    return rounded(block + draw_.uniform(kWallBeyondMin_m, kWallBeyondMax_m), 2);
  };
  const double x_lo = wall(block_x), x_hi = wall(block_x);
  const double y_lo = wall(block_y), y_hi = wall(block_y);
  s_.workspace_min_m = Eigen::Vector2d(-x_lo, -y_lo);
  s_.workspace_max_m = Eigen::Vector2d(x_hi, y_hi);
  s_.wall_height_m = 2.0;
  s_.wall_thickness_m = 0.1;
}

PartCounts Layout::drawCounts() {
  if (options_.counts) return *options_.counts;
  // Classes present (at least one), a total, and shares of it; then no more than kMaxFill of the
  // floor, so that most drawn parts fit.
  std::vector<sim::PartClass> present;
  for (sim::PartClass c : sim::kAllPartClasses) {
    if (draw_.chance(0.7)) present.push_back(c);
  }
  if (present.empty()) present.push_back(sim::kAllPartClasses[draw_.integer(0, 3)]);
  std::vector<double> weight;
  double weight_sum = 0.0;
  for (std::size_t i = 0; i < present.size(); ++i) {
    weight.push_back(draw_.uniform(0.2, 1.0));
    weight_sum += weight.back();
  }
  PartCounts counts{};
  const int n = draw_.integer(1, kGeneratorLimits.max_parts);
  for (int k = 0; k < n; ++k) {
    double u = draw_.uniform(0.0, weight_sum);
    std::size_t i = 0;
    while (i + 1 < present.size() && u >= weight[i]) u -= weight[i++];
    ++counts[classIndex(present[i])];
  }
  const Eigen::Vector2d inner = 2.0 * s_.tray.innerHalfSize();
  auto area = [&] {
    double a = 0.0;
    for (sim::PartClass c : sim::kAllPartClasses) {
      a += counts[classIndex(c)] * footprintArea(catalog_.at(c));
    }
    return a;
  };
  while (total(counts) > 1 && area() > kMaxFill * inner.x() * inner.y()) {
    // One part fewer, drawn uniformly among the parts.
    int k = draw_.integer(0, total(counts) - 1);
    for (int& c : counts) {
      if (k < c) {
        --c;
        break;
      }
      k -= c;
    }
  }
  return counts;
}

// A bin's footprint against a wall, in a corner or standing free; nullopt when the draw breaks a
// rule: each wall either near (a gap of 45..60 cm) or a corridor away, and a corridor from the
// table block and every other bin.
std::optional<Box2> Layout::drawBin(const Eigen::Vector2d& half, const std::vector<Box2>& placed) {
  const Box2 ws = workspace();
  const double mode = draw_.unit();
  auto against = [&](double lo, double hi, double h, bool at_lo) {
    const double gap = draw_.uniform(kWallGapMin_m, kWallGapMax_m);
    return at_lo ? lo + gap + h : hi - gap - h;
  };
  Eigen::Vector2d c;
  if (mode < 0.55) {  // against one wall, anywhere along it
    const int wall = draw_.integer(0, 3);
    const int along = wall < 2 ? 1 : 0, across = 1 - along;
    c[across] = against(ws.lo[across], ws.hi[across], half[across], wall % 2 == 0);
    c[along] = draw_.uniform(ws.lo[along] + half[along] + kWallGapMin_m,
                             ws.hi[along] - half[along] - kWallGapMin_m);
  } else if (mode < 0.8) {  // in a corner
    const bool lo_x = draw_.chance(0.5), lo_y = draw_.chance(0.5);
    c.x() = against(ws.lo.x(), ws.hi.x(), half.x(), lo_x);
    c.y() = against(ws.lo.y(), ws.hi.y(), half.y(), lo_y);
  } else {  // standing free, a corridor from every wall
    for (int k = 0; k < 2; ++k) {
      const double lo = ws.lo[k] + kCorridor_m + half[k], hi = ws.hi[k] - kCorridor_m - half[k];
      if (lo >= hi) return std::nullopt;
      c[k] = draw_.uniform(lo, hi);
    }
  }
  c = Eigen::Vector2d(rounded(c.x(), 2), rounded(c.y(), 2));
  const Box2 box = Box2::around(c, half);
  for (int k = 0; k < 2; ++k) {
    for (double gap : {box.lo[k] - ws.lo[k], ws.hi[k] - box.hi[k]}) {
      if (gap < kWallGapMin_m - 1e-9) return std::nullopt;
      if (gap > kWallGapMax_m + 1e-9 && gap < kCorridor_m) return std::nullopt;
    }
  }
  for (const Box2& other : table_block_) {
    if (distance(box, other) < kCorridor_m) return std::nullopt;
  }
  for (const Box2& other : placed) {
    if (distance(box, other) < kCorridor_m) return std::nullopt;
  }
  return box;
}

void Layout::placeBins(const PartCounts& wanted, GeneratorStats& stats) {
  // The table's poses with no bin yet: a tray the robot cannot serve is the option's fault, not
  // the bins'.
  try {
    sim::Scenario bare = s_;
    planning::completeCellPoses(bare, robot_);
  } catch (const sim::ScenarioError& error) {
    throw GeneratorError("--tray " + trayText() +
                         ": the robot cannot serve this tray: " + error.what());
  }
  std::vector<sim::PartClass> classes;
  for (sim::PartClass c : sim::kAllPartClasses) {
    if (wanted[classIndex(c)] > 0) classes.push_back(c);
  }
  const sim::Scenario without_bins = s_;
  std::string last_problem;
  for (int layout = 0; layout < kBinLayouts; ++layout) {
    ++stats.bin_layouts;
    s_ = without_bins;
    draw_.shuffle(classes);  // which bin is drawn first (and gets the most room)
    std::vector<Box2> placed;
    bool all = true;
    for (sim::PartClass c : classes) {
      const bool turned = draw_.chance(0.5);
      const Eigen::Vector2d half =
          0.5 * (turned ? Eigen::Vector2d(kBinSize_m.y(), kBinSize_m.x()) : kBinSize_m.head<2>());
      std::optional<Box2> box;
      for (int k = 0; k < kDrawsPerBin && !box; ++k) box = drawBin(half, placed);
      if (!box) {
        all = false;
        last_problem = "no room for the bin of " + std::string(sim::toString(c));
        break;
      }
      placed.push_back(*box);
      sim::BinSpec bin;
      bin.id = "bin_" + std::string(sim::toString(c));
      bin.part_class = c;
      // The centre as drawn (to the cm), not as the box's corners give it back.
      const Eigen::Vector2d mid = 0.5 * (box->lo + box->hi);
      const Eigen::Vector2d centre(rounded(mid.x(), 2), rounded(mid.y(), 2));
      bin.pose = {centre.x(), centre.y(), turned ? M_PI_2 : 0.0};
      bin.size_m = kBinSize_m;
      bin.wall_thickness_m = 0.02;
      bin.floor_thickness_m = 0.02;
      bin.color = binColor(c);
      s_.bins.push_back(bin);
    }
    if (!all) continue;
    // Every pose computed afresh, as a run loading the file will: a bin the base finds no free
    // face beside, or the arm does not reach from one, sends the whole arrangement back.
    try {
      planning::completeCellPoses(s_, robot_);
      return;
    } catch (const sim::ScenarioError& error) {
      last_problem = error.what();
    }
  }
  throw GeneratorError("seed " + std::to_string(options_.seed) + ": no arrangement of " +
                       std::to_string(classes.size()) + " bins around the " + trayText() +
                       " tray in " + std::to_string(kBinLayouts) +
                       " draws lets the robot place into each (last: " + last_problem + ")");
}

void Layout::placeStart() {
  const Box2 ws = workspace();
  const Box2 table = table_block_.front();
  std::vector<Box2> obstacles = table_block_;
  for (const sim::BinSpec& bin : s_.bins) {
    const bool turned = std::abs(std::sin(bin.pose.yaw)) > 0.5;
    const Eigen::Vector2d size = bin.size_m.head<2>();
    obstacles.push_back(Box2::around(Eigen::Vector2d(bin.pose.x, bin.pose.y),
                                     0.5 * (turned ? Eigen::Vector2d(size.y(), size.x()) : size)));
  }
  const Eigen::Vector2d half_base = 0.5 * robot_.footprint_m();
  for (int k = 0; k < kStartDraws; ++k) {
    const sim::Pose2 pose{rounded(draw_.uniform(ws.lo.x(), ws.hi.x()), 2),
                          rounded(draw_.uniform(ws.lo.y(), ws.hi.y()), 2),
                          rounded(draw_.uniform(-180.0, 180.0), 0) * M_PI / 180.0};
    const Box2 at = Box2::around(Eigen::Vector2d(pose.x, pose.y), Eigen::Vector2d::Zero());
    if (distance(at, table) < kStartFromTable_m) continue;
    // The turned footprint's bounding box: clear of the walls and of every obstacle.
    const double c = std::abs(std::cos(pose.yaw)), s = std::abs(std::sin(pose.yaw));
    const Eigen::Vector2d half(c * half_base.x() + s * half_base.y(),
                               s * half_base.x() + c * half_base.y());
    const Box2 footprint = Box2::around(Eigen::Vector2d(pose.x, pose.y), half);
    if (((footprint.lo - ws.lo).array() < kStartClearance_m).any() ||
        ((ws.hi - footprint.hi).array() < kStartClearance_m).any()) {
      continue;
    }
    const bool clear = std::all_of(obstacles.begin(), obstacles.end(), [&](const Box2& o) {
      return distance(footprint, o) >= kStartClearance_m;
    });
    if (!clear) continue;
    s_.start_pose = pose;
    return;
  }
  throw GeneratorError("seed " + std::to_string(options_.seed) + ": no free start pose " +
                       fixed(kStartFromTable_m, 1) + " m from the table (the bins fill the floor)");
}

// A pose for part `id` of class c inside the tray, 5 mm from every other part (`replacing`: the
// index of the one it replaces, -1 for none) and whole in one view point's footprint. The arm is
// checked on all parts at once afterwards (confirmReach): its check costs the same for one part
// as for many, nearly.
std::optional<sim::PartSpec> Layout::drawPart(sim::PartClass c, const std::string& id,
                                              int replacing, GeneratorStats& stats) {
  const sim::PartClassSpec& spec = catalog_.at(c);
  const Eigen::Vector2d inner =
      s_.tray.innerHalfSize() - Eigen::Vector2d::Constant(kPartWallMargin_m);
  sim::PartSpec part;
  part.id = id;
  part.part_class = c;
  double yaw_deg = 0.0;
  Eigen::Vector2d lo, hi;  // the footprint's extent about the part's origin at this yaw
  for (int k = 0; k < kDrawsPerPart; ++k) {
    if (k % kDrawsPerYaw == 0) {
      yaw_deg = draw_.chance(kAxisAlignedShare) ? 90.0 * draw_.integer(-1, 2)
                                                : rounded(draw_.uniform(-180.0, 180.0), 2);
      lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
      hi = -lo;
      for (const Eigen::Vector2d& p :
           sim::partFootprint(spec, {0.0, 0.0, yaw_deg * M_PI / 180.0})) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
    ++stats.part_draws;
    const Eigen::Vector2d from = -inner - lo, to = inner - hi;
    if ((from.array() > to.array()).any()) continue;  // this yaw does not fit the tray at all
    part.pose = {rounded(draw_.uniform(from.x(), to.x()), 4),
                 rounded(draw_.uniform(from.y(), to.y()), 4), yaw_deg * M_PI / 180.0};
    const std::vector<Eigen::Vector2d> corners = sim::partFootprint(spec, part.pose);
    const bool inside = std::all_of(corners.begin(), corners.end(), [&](const Eigen::Vector2d& p) {
      return (p.array().abs() <= inner.array()).all();
    });
    if (!inside) continue;  // rounding pushed it over
    bool apart = true;
    for (std::size_t i = 0; i < s_.parts.size() && apart; ++i) {
      const sim::PartSpec& o = s_.parts[i];
      apart = static_cast<int>(i) == replacing ||
              separation(corners, sim::partFootprint(catalog_.at(o.part_class), o.pose)) >=
                  kPartSeparation_m;
    }
    if (!apart) continue;
    const bool seen = std::any_of(footprints_.begin(), footprints_.end(), [&](const auto& f) {
      return std::all_of(corners.begin(), corners.end(),
                         [&](const Eigen::Vector2d& p) { return f.contains(p, kViewMargin_m); });
    });
    if (!seen) continue;
    part.X_WO = Eigen::Isometry3d::Identity();
    part.X_WO.linear() =
        Eigen::AngleAxisd(part.pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    part.X_WO.translation() = Eigen::Vector3d(part.pose.x, part.pose.y, s_.tray.floor_top_z_m);
    return part;
  }
  return std::nullopt;
}

std::string Layout::noPose(const std::string& id) const {
  return id + " found no pose in " + std::to_string(kDrawsPerPart) +
         " draws (inside the tray, 5 mm from the others, whole in one camera view and graspable)";
}

// The robot's own check of every part (planning::checkPartsReachable, as `scenario validate` runs
// it); a part it refuses is drawn again elsewhere. False (and why) when an exact count's part
// finds no graspable pose; a drawn count's part is dropped instead.
bool Layout::confirmReach(bool exact, GeneratorStats& stats, std::string* why) {
  std::map<std::string, int> refused;  // per part id
  // The check goes through the parts in order, each against the static scene alone: the parts
  // before the one it refuses need no second look.
  std::size_t verified = 0;
  for (;;) {
    ++stats.reach_checks;
    sim::Scenario rest = s_;
    rest.parts.assign(s_.parts.begin() + static_cast<std::ptrdiff_t>(verified), s_.parts.end());
    int index = -1;
    try {
      planning::checkPartsReachable(rest, robot_, catalog_);
      return true;
    } catch (const sim::ScenarioError& error) {
      // It names the part it refuses at /parts/<i>/pose.
      const std::string& where = error.where();
      constexpr std::string_view kPrefix = "/parts/";
      if (where.rfind(kPrefix, 0) != 0) throw;
      index = static_cast<int>(verified) + std::stoi(where.substr(kPrefix.size()));
      verified = static_cast<std::size_t>(index);
    }
    sim::PartSpec& part = s_.parts.at(static_cast<std::size_t>(index));
    std::optional<sim::PartSpec> again;
    if (++refused[part.id] * kDrawsPerYaw <= kDrawsPerPart) {
      again = drawPart(part.part_class, part.id, index, stats);
    }
    if (again) {
      part = *again;
      continue;
    }
    if (exact) {
      *why = noPose(part.id);
      return false;
    }
    // The class's last part takes the dropped one's id, so that ids stay 1..n.
    const sim::PartClass c = part.part_class;
    const std::string dropped_id = part.id;
    const std::string last_id =
        std::string(sim::toString(c)) + "_" + std::to_string(placed_[classIndex(c)]);
    s_.parts.erase(s_.parts.begin() + index);
    for (sim::PartSpec& p : s_.parts) {
      if (p.id == last_id) p.id = dropped_id;
    }
    --placed_[classIndex(c)];
    ++stats.parts_dropped;
  }
}

// One placement of every part in `order`; false (and why) when an exact count does not fit. A
// drawn count that does not fit loses that class's remaining parts instead.
bool Layout::placeAll(const std::vector<sim::PartClass>& order, bool exact, GeneratorStats& stats,
                      std::string* why) {
  s_.parts.clear();
  placed_ = {};
  std::vector<bool> given_up(4, false);
  for (sim::PartClass c : order) {
    if (given_up[classIndex(c)]) {
      ++stats.parts_dropped;
      continue;
    }
    const std::string id =
        std::string(sim::toString(c)) + "_" + std::to_string(placed_[classIndex(c)] + 1);
    std::optional<sim::PartSpec> part = drawPart(c, id, -1, stats);
    if (!part) {
      if (exact) {
        *why = noPose(id);
        return false;
      }
      given_up[classIndex(c)] = true;
      ++stats.parts_dropped;
      continue;
    }
    s_.parts.push_back(*part);
    ++placed_[classIndex(c)];
  }
  return confirmReach(exact, stats, why);
}

void Layout::placeParts(const PartCounts& wanted, GeneratorStats& stats) {
  footprints_ = planning::viewFootprints(s_, robot_);
  // The largest parts first: they need the most room, and the small ones fill what is left.
  std::vector<sim::PartClass> classes(std::begin(sim::kAllPartClasses),
                                      std::end(sim::kAllPartClasses));
  std::stable_sort(classes.begin(), classes.end(), [&](sim::PartClass a, sim::PartClass b) {
    return footprintArea(catalog_.at(a)) > footprintArea(catalog_.at(b));
  });
  std::vector<sim::PartClass> order;
  for (sim::PartClass c : classes) order.insert(order.end(), wanted[classIndex(c)], c);
  const bool exact = options_.counts.has_value();
  std::string why;
  for (int round = 0; round < (exact ? kPlacementRounds : 1); ++round) {
    if (placeAll(order, exact, stats, &why)) return;
  }
  throw GeneratorError("more parts than fit: placed " + std::to_string(total(placed_)) + " of " +
                       std::to_string(total(wanted)) + " (" + countsText(placed_, wanted) +
                       ") in the " + trayText() + " tray in " + std::to_string(kPlacementRounds) +
                       " tries: " + why + "; give fewer --counts or a larger --tray");
}

void Layout::finish(GeneratorStats& stats) {
  for (;;) {
    // Bins of classes that lost every part go; the poses are then computed again without them,
    // as a run loading the file will, and the parts checked against those.
    const std::size_t before = s_.bins.size();
    std::erase_if(
        s_.bins, [&](const sim::BinSpec& bin) { return placed_[classIndex(bin.part_class)] == 0; });
    if (s_.bins.size() == before) break;
    s_.view_points.clear();
    s_.candidate_base_poses.clear();
    s_.look_at_table_rad.clear();
    for (sim::BinSpec& bin : s_.bins) bin.place_pose_id.clear();
    try {
      planning::completeCellPoses(s_, robot_);
    } catch (const sim::ScenarioError& error) {
      throw GeneratorError("seed " + std::to_string(options_.seed) +
                           ": without the bins of the classes that did not fit: " + error.what());
    }
    footprints_ = planning::viewFootprints(s_, robot_);
    std::string why;
    confirmReach(false, stats, &why);
  }
  std::vector<sim::PartClass> present;
  for (sim::PartClass c : sim::kAllPartClasses) {
    if (placed_[classIndex(c)] > 0) present.push_back(c);
  }
  draw_.shuffle(present);
  s_.collection_order.clear();
  for (sim::PartClass c : present) {
    sim::CollectionStep step;
    step.part_class = c;
    step.n_objects = placed_[classIndex(c)];
    step.n_attempts = kAttempts;
    step.bin_id = "bin_" + std::string(sim::toString(c));
    s_.collection_order.push_back(step);
  }
  if (options_.obstacles) {
    // Case B's policy: a person-sized box or cylinder on the way to a bin or the other side.
    sim::ObstaclePolicy& p = s_.obstacle_policy;
    p.enabled = true;
    p.on_drive_to_bin = true;
    p.on_drive_to_other_side = true;
    p.ahead_min_m = 1.5;
    p.ahead_max_m = 3.0;
    p.lateral_max_m = 0.1;
    p.lifetime_s = 25.0;
    p.probability = 1.0;
    p.shapes = {{sim::ObstacleShapeSpec::Kind::kCylinder, Eigen::Vector3d(0.5, 0.5, 1.8)},
                {sim::ObstacleShapeSpec::Kind::kBox, Eigen::Vector3d(0.5, 0.4, 1.8)}};
  }
}

ordered_json poseJson(const sim::Pose2& p) {
  // Degrees to 0.01: what the draws used, so that the file and the checked scenario agree.
  return {{"x", p.x}, {"y", p.y}, {"yaw_deg", std::round(p.yaw * 180.0 / M_PI * 100.0) / 100.0}};
}

// sim::Rgb holds floats: written to 3 decimals, 0.05 stays 0.05 in the file.
ordered_json rgbJson(const sim::Rgb& c) {
  return ordered_json::array({rounded(c.r, 3), rounded(c.g, 3), rounded(c.b, 3)});
}

ordered_json Layout::json() const {
  const sim::TraySpec& t = s_.tray;
  std::string parts_text;
  for (sim::PartClass c : sim::kAllPartClasses) {
    if (placed_[classIndex(c)] == 0) continue;
    parts_text += (parts_text.empty() ? "" : ", ") + std::to_string(placed_[classIndex(c)]) + " " +
                  std::string(sim::toString(c));
  }
  std::string description = "Generated layout, seed " + std::to_string(options_.seed) + ": a " +
                            trayText() + " tray with " + std::to_string(total(placed_)) +
                            " parts (" + parts_text + ")";
  description += options_.obstacles ? "; obstacles on the drives to bins and sides." : ".";
  ordered_json out;
  out["name"] = s_.name;
  out["description"] = description;
  out["robot"] = "robot/kmr_iiwa.json";
  out["catalog"] = "parts/catalog.json";
  out["tree"] = "trees/sort_battery.xml";
  out["workspace"] = {{"min_m", {s_.workspace_min_m.x(), s_.workspace_min_m.y()}},
                      {"max_m", {s_.workspace_max_m.x(), s_.workspace_max_m.y()}},
                      {"wall_height_m", s_.wall_height_m},
                      {"wall_thickness_m", s_.wall_thickness_m}};
  out["tray"] = {{"center_m", {t.center_m.x(), t.center_m.y()}},
                 {"outer_size_m", {t.outer_size_m.x(), t.outer_size_m.y()}},
                 {"floor_top_z_m", t.floor_top_z_m},
                 {"floor_thickness_m", t.floor_thickness_m},
                 {"wall_height_m", t.wall_height_m},
                 {"wall_thickness_m", t.wall_thickness_m},
                 {"table_size_m", {t.table_size_m.x(), t.table_size_m.y()}},
                 {"tray_color", rgbJson(t.tray_color)},
                 {"table_color", rgbJson(t.table_color)}};
  ordered_json bodies = ordered_json::array();
  for (const sim::StaticBodySpec& b : s_.static_bodies) {
    ordered_json boxes = ordered_json::array();
    for (const sim::StaticBox& box : b.boxes) {
      boxes.push_back({{"center_m", {box.center_m.x(), box.center_m.y(), box.center_m.z()}},
                       {"size_m", {box.size_m.x(), box.size_m.y(), box.size_m.z()}}});
    }
    bodies.push_back({{"name", b.name}, {"color", rgbJson(b.color)}, {"boxes", boxes}});
  }
  out["static_bodies"] = bodies;
  ordered_json bins = ordered_json::array();
  for (const sim::BinSpec& b : s_.bins) {
    bins.push_back({{"id", b.id},
                    {"class", std::string(sim::toString(b.part_class))},
                    {"pose", poseJson(b.pose)},
                    {"size_m", {b.size_m.x(), b.size_m.y(), b.size_m.z()}},
                    {"wall_thickness_m", b.wall_thickness_m},
                    {"floor_thickness_m", b.floor_thickness_m},
                    {"color", rgbJson(b.color)}});
  }
  out["bins"] = bins;
  ordered_json parts = ordered_json::array();
  for (const sim::PartSpec& p : s_.parts) {
    parts.push_back({{"id", p.id},
                     {"class", std::string(sim::toString(p.part_class))},
                     {"pose", poseJson(p.pose)}});
  }
  out["parts"] = parts;
  ordered_json order = ordered_json::array();
  for (const sim::CollectionStep& step : s_.collection_order) {
    order.push_back(
        {{"class", std::string(sim::toString(step.part_class))}, {"n_attempts", step.n_attempts}});
  }
  out["collection_order"] = order;
  out["start_pose"] = poseJson(s_.start_pose);
  if (s_.obstacle_policy.enabled) {
    const sim::ObstaclePolicy& p = s_.obstacle_policy;
    ordered_json shapes = ordered_json::array();
    for (const sim::ObstacleShapeSpec& shape : p.shapes) {
      if (shape.kind == sim::ObstacleShapeSpec::Kind::kCylinder) {
        shapes.push_back({{"kind", "cylinder"},
                          {"radius_m", 0.5 * shape.size_m.x()},
                          {"height_m", shape.size_m.z()}});
      } else {
        shapes.push_back(
            {{"kind", "box"}, {"size_m", {shape.size_m.x(), shape.size_m.y(), shape.size_m.z()}}});
      }
    }
    out["obstacle_policy"] = {{"enabled", true},
                              {"on_drive_to_bin", p.on_drive_to_bin},
                              {"on_drive_to_other_side", p.on_drive_to_other_side},
                              {"ahead_min_m", p.ahead_min_m},
                              {"ahead_max_m", p.ahead_max_m},
                              {"lateral_max_m", p.lateral_max_m},
                              {"lifetime_s", p.lifetime_s},
                              {"probability", p.probability},
                              {"shapes", shapes}};
  }
  return out;
}

void checkOptions(const GeneratorOptions& options) {
  const GeneratorLimits& l = kGeneratorLimits;
  if (options.tray_size_m) {
    const Eigen::Vector2d& size = *options.tray_size_m;
    const std::string text = fixed(size.x(), 2) + "x" + fixed(size.y(), 2);
    if (!(size.x() >= l.min_length_m && size.x() <= l.max_length_m)) {
      throw GeneratorError("--tray " + text + ": the length must be " + fixed(l.min_length_m, 1) +
                           " .. " + fixed(l.max_length_m, 1) +
                           " m (docs/scenario.md, \"Generated layouts\")");
    }
    if (!(size.y() >= l.min_width_m && size.y() <= l.max_width_m)) {
      throw GeneratorError("--tray " + text + ": the width must be " + fixed(l.min_width_m, 2) +
                           " .. " + fixed(l.max_width_m, 2) +
                           " m: the camera sees the tray from its two long sides, 0.66 m of it "
                           "from each, and a narrower table leaves the KR500s in the way "
                           "(docs/scenario.md, \"Generated layouts\")");
    }
  }
  if (options.counts) {
    for (int c : *options.counts) {
      if (c < 0 || c > l.max_parts) {
        throw GeneratorError("--counts: each count must be 0 .. " + std::to_string(l.max_parts));
      }
    }
    const int n = total(*options.counts);
    if (n < 1 || n > l.max_parts) {
      throw GeneratorError("--counts: " + std::to_string(n) + " parts in all; expected 1 .. " +
                           std::to_string(l.max_parts));
    }
  }
}

}  // namespace

ScenarioGenerator::ScenarioGenerator(const std::string& source_root)
    : source_root_(source_root),
      assets_dir_(fs::absolute(fs::path(source_root) / "assets").lexically_normal().string()),
      robot_(sim::RobotModel::load(assets_dir_ + "/robot/kmr_iiwa.json")),
      catalog_(sim::PartCatalog::load(assets_dir_ + "/parts/catalog.json")) {}

namespace {

// The layout as a run will read it: written out (poses rounded as in the file), loaded, its poses
// computed and every part checked. The grasp check's IK may decide a part at the edge of the
// arm's reach differently for the rounded pose than for the drawn one; such a part is dropped
// (drawn counts) or the counts are refused (explicit ones).
void confirmAsLoaded(ordered_json& out, bool exact, const sim::RobotModel& robot,
                     const sim::PartCatalog& catalog, const std::string& assets_dir) {
  namespace fs = std::filesystem;
  const fs::path file =
      fs::temp_directory_path() / ("evbsort-generated-" + std::to_string(::getpid()) + "-" +
                                   out["name"].get<std::string>() + ".json");
  for (int round = 0;; ++round) {
    {
      std::ofstream f(file);
      f << out.dump(1);
    }
    try {
      const sim::Scenario s = planning::loadCompleteScenario(file.string(), assets_dir);
      planning::checkPartsReachable(s, robot, catalog);
      fs::remove(file);
      return;
    } catch (const sim::ScenarioError& error) {
      fs::remove(file);
      constexpr std::string_view kPrefix = "/parts/";
      const std::string& where = error.where();
      if (where.rfind(kPrefix, 0) != 0 || exact || round >= 20) {
        throw GeneratorError(std::string("more parts than fit: as a run loads it, ") +
                             error.what());
      }
      const std::size_t index = std::stoul(where.substr(kPrefix.size()));
      const std::string part_class = out["parts"].at(index)["class"].get<std::string>();
      out["parts"].erase(out["parts"].begin() + static_cast<std::ptrdiff_t>(index));
      const bool left = std::any_of(out["parts"].begin(), out["parts"].end(),
                                    [&](const auto& p) { return p["class"] == part_class; });
      if (!left) {
        auto drop = [&](ordered_json& list) {
          for (auto it = list.begin(); it != list.end(); ++it) {
            if ((*it)["class"] == part_class) {
              list.erase(it);
              return;
            }
          }
        };
        drop(out["bins"]);
        drop(out["collection_order"]);
      }
      if (out["parts"].empty()) {
        throw GeneratorError(std::string("no part fits as a run loads the layout: ") +
                             error.what());
      }
    }
  }
}

}  // namespace

ordered_json ScenarioGenerator::generate(const GeneratorOptions& options,
                                         GeneratorStats* stats) const {
  checkOptions(options);
  const auto t0 = std::chrono::steady_clock::now();
  GeneratorStats local;
  Layout layout(options, robot_, catalog_, assets_dir_);
  layout.build(local);
  ordered_json out = layout.json();
  confirmAsLoaded(out, options.counts.has_value(), robot_, catalog_, assets_dir_);
  local.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats != nullptr) *stats = local;
  return out;
}

TrayCheck ScenarioGenerator::checkTray(const Eigen::Vector2d& size) const {
  GeneratorOptions options;
  options.tray_size_m = size;
  return Layout(options, robot_, catalog_, assets_dir_).checkTray();
}

ordered_json generateScenario(const GeneratorOptions& options, const std::string& source_root) {
  return ScenarioGenerator(source_root).generate(options);
}

Eigen::Vector2d parseTraySize(const std::string& text) {
  const std::size_t x = text.find_first_of("xX");
  double v[2] = {0.0, 0.0};
  bool ok = x != std::string::npos;
  const std::string halves[2] = {ok ? text.substr(0, x) : "", ok ? text.substr(x + 1) : ""};
  for (int k = 0; k < 2 && ok; ++k) {
    const char* begin = halves[k].data();
    const char* end = begin + halves[k].size();
    const auto [ptr, ec] = std::from_chars(begin, end, v[k]);
    ok = !halves[k].empty() && ec == std::errc() && ptr == end && std::isfinite(v[k]);
  }
  if (!ok) {
    throw GeneratorError("--tray '" + text +
                         "': expected LENGTHxWIDTH in metres, the outer size, e.g. 2.2x1.2");
  }
  GeneratorOptions check;
  check.tray_size_m = Eigen::Vector2d(v[0], v[1]);
  checkOptions(check);
  return *check.tray_size_m;
}

PartCounts parseCounts(const std::string& text) {
  PartCounts counts{};
  std::size_t start = 0;
  int k = 0;
  bool ok = true;
  while (ok) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    int value = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    ok = k < 4 && !item.empty() && ec == std::errc() && ptr == item.data() + item.size();
    if (ok) counts[static_cast<std::size_t>(k++)] = value;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (!ok || k != 4) {
    throw GeneratorError("--counts '" + text +
                         "': expected four whole numbers a,b,m,l: cover plates A, cover plates B, "
                         "battery modules, L-brackets (e.g. 5,3,8,7)");
  }
  GeneratorOptions check;
  check.counts = counts;
  checkOptions(check);
  return counts;
}

std::optional<std::uint64_t> generatedLayoutSeed(const std::string& name) {
  constexpr std::string_view kPrefix = "gen:";
  if (name.rfind(kPrefix, 0) != 0) return std::nullopt;
  const std::string digits = name.substr(kPrefix.size());
  std::uint64_t seed = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), seed);
  if (digits.empty() || ec != std::errc() || ptr != digits.data() + digits.size()) {
    throw GeneratorError("'" + name +
                         "': a generated layout is gen:S with S a whole number (its seed)");
  }
  return seed;
}

std::string generatedScenarioPath(std::uint64_t seed, const std::string& dir) {
  return fs::absolute(fs::path(dir) / ("gen_" + std::to_string(seed) + ".json"))
      .lexically_normal()
      .string();
}

std::string writeGeneratedScenario(std::uint64_t seed, const std::string& dir,
                                   const std::string& source_root, bool replace_other,
                                   bool* kept_other) {
  return writeGeneratedScenario(ScenarioGenerator(source_root), seed, dir, replace_other,
                                kept_other);
}

std::string writeGeneratedScenario(const ScenarioGenerator& generator, std::uint64_t seed,
                                   const std::string& dir, bool replace_other, bool* kept_other) {
  if (kept_other != nullptr) *kept_other = false;
  GeneratorOptions options;
  options.seed = seed;
  const std::string text = generator.generate(options).dump(1) + "\n";
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw GeneratorError("cannot create " + dir + ": " + error.message());
  const fs::path path = generatedScenarioPath(seed, dir);
  if (fs::exists(path)) {
    std::ifstream in(path);
    std::stringstream old;
    old << in.rdbuf();
    if (old.str() == text) return path.string();
    if (!replace_other) {
      if (kept_other != nullptr) *kept_other = true;
      return path.string();
    }
  }
  // Through a file beside it and a rename: a reader (another trial) never sees half a file.
  const fs::path partial = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(partial);
    out << text;
    if (!out) throw GeneratorError("cannot write " + partial.string());
  }
  fs::rename(partial, path, error);
  if (error) throw GeneratorError("cannot write " + path.string() + ": " + error.message());
  return path.string();
}

std::string scenarioFileFor(const std::string& name_or_path, const std::string& source_root) {
  const std::optional<std::uint64_t> seed = generatedLayoutSeed(name_or_path);
  if (!seed) return name_or_path;
  // Per user: another user's folder in a shared /tmp would not be writable.
  const fs::path dir =
      fs::temp_directory_path() / ("evbsort-layouts-" + std::to_string(::getuid()));
  return writeGeneratedScenario(*seed, dir.string(), source_root, true);
}

}  // namespace evb::server
