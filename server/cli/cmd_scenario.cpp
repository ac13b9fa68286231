// `evbsort scenario generate --seed S [--tray LxW] [--counts a,b,m,l] [--obstacles] --out F` and
// `evbsort scenario validate F`: random valid layouts, and the check a run makes of a scenario
// file (its poses computed where it leaves them out, every part seen and graspable).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "planning/cell_poses.h"
#include "server/cli/commands.h"
#include "server/cli/scenario_generator.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;

struct ScenarioOptions {
  std::uint64_t seed = 1;
  std::string tray;
  std::string counts;
  bool obstacles = false;
  std::string out;
  std::string file;
  bool json = false;
};

// A rectangle of the floor plan turned by yaw about its centre.
struct FloorRect {
  Eigen::Vector2d centre;
  Eigen::Vector2d half;
  double yaw = 0.0;
};

// The workspace's floor that the table, the static bodies and the bins leave free (m^2): the
// cells of a fine grid whose centre none of them covers, so that overlapping boxes count once.
double freeFloorArea(const sim::Scenario& s) {
  std::vector<FloorRect> rects;
  rects.push_back({s.tray.center_m, 0.5 * s.tray.table_size_m.cwiseMax(s.tray.outer_size_m), 0.0});
  for (const sim::StaticBodySpec& body : s.static_bodies) {
    for (const sim::StaticBox& box : body.boxes) {
      rects.push_back({box.center_m.head<2>(), 0.5 * box.size_m.head<2>(), box.yaw_rad});
    }
  }
  for (const sim::BinSpec& bin : s.bins) {
    rects.push_back(
        {Eigen::Vector2d(bin.pose.x, bin.pose.y), 0.5 * bin.size_m.head<2>(), bin.pose.yaw});
  }
  const Eigen::Vector2d size = s.workspace_max_m - s.workspace_min_m;
  // 5 mm cells, coarser on a workspace so big that the grid would pass 4 million cells.
  const double cell = std::max(0.005, std::sqrt(size.x() * size.y() / 4e6));
  const int nx = static_cast<int>(std::ceil(size.x() / cell));
  const int ny = static_cast<int>(std::ceil(size.y() / cell));
  std::vector<bool> covered(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), false);
  for (const FloorRect& r : rects) {
    // Only the cells under the rectangle's bounding box are tested against it.
    const double c = std::abs(std::cos(r.yaw)), sn = std::abs(std::sin(r.yaw));
    const Eigen::Vector2d reach(c * r.half.x() + sn * r.half.y(), sn * r.half.x() + c * r.half.y());
    const Eigen::Vector2d lo = (r.centre - reach - s.workspace_min_m) / cell;
    const Eigen::Vector2d hi = (r.centre + reach - s.workspace_min_m) / cell;
    const int i0 = std::max(0, static_cast<int>(std::floor(lo.x())));
    const int i1 = std::min(nx - 1, static_cast<int>(std::ceil(hi.x())));
    const int j0 = std::max(0, static_cast<int>(std::floor(lo.y())));
    const int j1 = std::min(ny - 1, static_cast<int>(std::ceil(hi.y())));
    const Eigen::Rotation2Dd R_inv(-r.yaw);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p =
            s.workspace_min_m + Eigen::Vector2d((i + 0.5) * cell, (j + 0.5) * cell);
        const Eigen::Vector2d local = R_inv * (p - r.centre);
        if ((local.array().abs() <= r.half.array()).all()) {
          covered[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) +
                  static_cast<std::size_t>(i)] = true;
        }
      }
    }
  }
  // Cells past the workspace's edge (the last row and column) count by the part inside it.
  double free_area = 0.0;
  for (int j = 0; j < ny; ++j) {
    const double h = std::min(cell, size.y() - j * cell);
    for (int i = 0; i < nx; ++i) {
      if (covered[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) +
                  static_cast<std::size_t>(i)]) {
        continue;
      }
      free_area += std::min(cell, size.x() - i * cell) * h;
    }
  }
  return free_area;
}

int generate(const ScenarioOptions& o, const GlobalOptions& globals) {
  if (o.out.empty()) throw std::invalid_argument("--out FILE is required");
  GeneratorOptions options;
  options.seed = o.seed;
  if (!o.tray.empty()) options.tray_size_m = parseTraySize(o.tray);
  if (!o.counts.empty()) options.counts = parseCounts(o.counts);
  options.obstacles = o.obstacles;
  GeneratorStats stats;
  const nlohmann::ordered_json scenario =
      ScenarioGenerator(globals.source_root).generate(options, &stats);
  const fs::path folder = fs::path(o.out).parent_path();
  if (!folder.empty()) fs::create_directories(folder);
  std::ofstream out(o.out);
  out << scenario.dump(1) << '\n';
  if (!out) throw std::runtime_error("cannot write " + o.out);
  const auto& size = scenario["tray"]["outer_size_m"];
  std::printf(
      "%s: %s, tray %.2f x %.2f m, %zu parts, %zu bins; generated in %.2f s (%d part draws, %d "
      "reach checks, %d bin arrangements%s)\n",
      o.out.c_str(), scenario["name"].get<std::string>().c_str(), size[0].get<double>(),
      size[1].get<double>(), scenario["parts"].size(), scenario["bins"].size(), stats.wall_time_s,
      stats.part_draws, stats.reach_checks, stats.bin_layouts,
      stats.parts_dropped > 0
          ? (", " + std::to_string(stats.parts_dropped) + " drawn parts did not fit").c_str()
          : "");
  return 0;
}

int validate(const ScenarioOptions& o, const GlobalOptions& globals) {
  const std::string path = sim::scenarioPath(o.file, globals.source_root);
  planning::CellPosesSummary summary;
  const sim::Scenario s =
      planning::loadCompleteScenario(path, globals.source_root + "/assets", &summary);
  const sim::RobotModel robot = sim::RobotModel::load(s.robot_file);
  const sim::PartCatalog catalog = sim::PartCatalog::load(s.catalog_file);
  const auto t0 = std::chrono::steady_clock::now();
  planning::checkPartsReachable(s, robot, catalog);
  const double check_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<std::pair<std::string, int>> per_class;
  for (sim::PartClass c : sim::kAllPartClasses) {
    int n = 0;
    for (const sim::PartSpec& p : s.parts) n += p.part_class == c ? 1 : 0;
    if (n > 0) per_class.emplace_back(std::string(sim::toString(c)), n);
  }
  // What completeCellPoses filled in and what the file gave. Place poses live among the
  // candidate base poses; the rest of those stand beside the table.
  std::set<std::string> place_ids;
  for (const sim::BinSpec& b : s.bins) place_ids.insert(b.place_pose_id);
  const int place_computed = static_cast<int>(summary.place_poses.size());
  const int place_given = static_cast<int>(s.bins.size()) - place_computed;
  const int table_candidates =
      static_cast<int>(s.candidate_base_poses.size()) - static_cast<int>(place_ids.size());
  struct Entry {
    std::string what;
    int count;
    bool computed;
  };
  const std::vector<Entry> entries = {
      {"view_points", static_cast<int>(s.view_points.size()), summary.view_points},
      {"look_at_table_rad", 1, summary.look_at_table},
      {"candidate_base_poses", table_candidates, summary.candidate_base_poses},
      {"place_poses", place_computed, true},
      {"place_poses", place_given, false}};
  const Eigen::Vector2d ws = s.workspace_max_m - s.workspace_min_m;
  const double free_area = freeFloorArea(s);

  if (o.json) {
    nlohmann::ordered_json parts = nlohmann::ordered_json::object();
    for (const auto& [name, n] : per_class) parts[name] = n;
    nlohmann::ordered_json bins = nlohmann::ordered_json::array();
    for (const sim::BinSpec& b : s.bins) {
      bins.push_back(
          {{"id", b.id}, {"x", b.pose.x}, {"y", b.pose.y}, {"place_pose", b.place_pose_id}});
    }
    nlohmann::ordered_json computed = nlohmann::ordered_json::object();
    nlohmann::ordered_json given = nlohmann::ordered_json::object();
    for (const Entry& e : entries) {
      if (e.count > 0) (e.computed ? computed : given)[e.what] = e.count;
    }
    const nlohmann::ordered_json out = {
        {"name", s.name},
        {"file", path},
        {"tray_m", {s.tray.outer_size_m.x(), s.tray.outer_size_m.y()}},
        {"parts", parts},
        {"bins", bins},
        {"workspace_area_m2", ws.x() * ws.y()},
        {"free_floor_m2", free_area},
        {"computed", computed},
        {"given", given},
        {"compute_s", summary.wall_time_s},
        {"reach_check_s", check_s}};
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  std::printf("scenario %s (%s)\n", s.name.c_str(), path.c_str());
  std::printf("tray: %.2f x %.2f m outside, centre (%.2f, %.2f)\n", s.tray.outer_size_m.x(),
              s.tray.outer_size_m.y(), s.tray.center_m.x(), s.tray.center_m.y());
  std::string parts_text;
  for (const auto& [name, n] : per_class) {
    parts_text += (parts_text.empty() ? "" : ", ") + name + " " + std::to_string(n);
  }
  std::printf("parts: %zu (%s)\n", s.parts.size(), parts_text.c_str());
  std::printf("bins: %zu\n", s.bins.size());
  for (const sim::BinSpec& b : s.bins) {
    std::printf("  %-22s at (%.2f, %.2f), placed from %s\n", b.id.c_str(), b.pose.x, b.pose.y,
                b.place_pose_id.c_str());
  }
  std::printf("free floor: %.2f m^2 of the %.2f m^2 workspace (minus table, static bodies, bins)\n",
              free_area, ws.x() * ws.y());
  std::string computed, given;
  for (const Entry& e : entries) {
    if (e.count == 0) continue;
    std::string& list = e.computed ? computed : given;
    list += (list.empty() ? "" : ", ") + e.what +
            (e.what == "look_at_table_rad" ? "" : " " + std::to_string(e.count));
  }
  if (computed.empty()) {
    std::printf("computed: nothing\n");
  } else {
    std::printf("computed: %s (in %.3f s)\n", computed.c_str(), summary.wall_time_s);
  }
  std::printf("given: %s\n", given.empty() ? "nothing" : given.c_str());
  std::printf("every part is seen whole from a view point and graspable (checked in %.2f s)\n",
              check_s);
  return 0;
}

// The grid of tray sizes the robot serves, asked of the planners (ScenarioGenerator::checkTray):
// how the generator's limits were found (docs/scenario.md, "Generated layouts").
int printLimits(const GlobalOptions& globals) {
  const ScenarioGenerator generator(globals.source_root);
  std::map<std::string, std::string> kinds;  // a letter per kind of problem, and its first text
  auto letter = [&](const std::string& problem) {
    std::string key = "?";
    if (problem.find("too wide") != std::string::npos) {
      key = "w";
    } else if (problem.find("no view point sees") != std::string::npos) {
      key = "u";
    } else if (problem.find("/view_points") != std::string::npos) {
      key = "v";
    } else if (problem.find("/candidate_base_poses") != std::string::npos) {
      key = "c";
    } else if (problem.find("/look_at_table_rad") != std::string::npos) {
      key = "l";
    }
    kinds.emplace(key, problem);
    return key;
  };
  std::printf("tray outer size: length along x (columns, m) by width along y (rows, m)\n");
  std::printf(
      "  +: the robot serves it; a letter: why not (below); band: the tray floor one view "
      "point sees across\n");
  std::printf("%6s ", "");
  for (int i = 0; i <= 30; ++i) std::printf("%s", i % 5 == 0 ? "|" : " ");
  std::printf("\n%6s ", "");
  for (int i = 0; i <= 30; i += 5) std::printf("%-5.1f", 0.5 + 0.1 * i);
  std::printf("\n");
  for (int j = 0; j <= 20; ++j) {
    const double width = 0.4 + 0.05 * j;
    std::printf("%6.2f ", width);
    double band = 0.0;
    for (int i = 0; i <= 30; ++i) {
      const double length = 0.5 + 0.1 * i;
      const TrayCheck check = generator.checkTray(Eigen::Vector2d(length, width));
      std::printf("%s", check.problem.empty() ? "+" : letter(check.problem).c_str());
      if (check.problem.empty()) band = std::max(band, check.band_depth_m);
    }
    if (band > 0.0) std::printf("  band %.2f m", band);
    std::printf("\n");
  }
  for (const auto& [key, text] : kinds) std::printf("%s: %s\n", key.c_str(), text.c_str());
  return 0;
}

}  // namespace

void addScenarioCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  auto o = std::make_shared<ScenarioOptions>();
  CLI::App* scenario = app.add_subcommand(
      "scenario", "Generate random valid workstation layouts, or check a scenario file");
  scenario->require_subcommand(1);

  CLI::App* gen = scenario->add_subcommand(
      "generate", "Write a random layout (docs/scenario.md, \"Generated layouts\")");
  gen->add_option("--seed", o->seed, "The layout's seed (gen:S runs seed S's default layout)")
      ->required();
  gen->add_option("--tray", o->tray,
                  "Outer tray size LxW in metres (length 0.8-3.0, width 0.85-1.3); default drawn");
  gen->add_option("--counts", o->counts,
                  "Parts per class a,b,m,l (cover plates A, B, modules, brackets; 1-40 in all); "
                  "default drawn");
  gen->add_flag("--obstacles", o->obstacles, "Add case B's obstacle policy");
  gen->add_option("--out", o->out, "The scenario JSON to write")->required();
  gen->callback(
      [&globals, &action, o] { action = [&globals, o] { return generate(*o, globals); }; });

  CLI::App* limits = scenario->add_subcommand(
      "limits", "Print which tray sizes the robot serves, as the planners compute its poses");
  limits->callback([&globals, &action] { action = [&globals] { return printLimits(globals); }; });

  CLI::App* check = scenario->add_subcommand(
      "validate",
      "Load a scenario as a run does (poses it leaves out computed) and check every part");
  check->add_option("file", o->file, "case_a, case_b, mini or a scenario PATH")->required();
  check->add_flag("--json", o->json, "Print the summary as JSON");
  check->callback(
      [&globals, &action, o] { action = [&globals, o] { return validate(*o, globals); }; });
}

}  // namespace evb::server
