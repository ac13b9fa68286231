// Summaries of trials: means and standard deviations over the trials, the JSON report and the
// text table printed by `evbsort run`.
#include "server/mission/mission_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numeric>

namespace evb::server {
namespace {

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;
};

// Sample standard deviation (n - 1), as a table over trials reports it; 0 for a single trial.
MeanStd meanStd(const std::vector<double>& values) {
  MeanStd result;
  if (values.empty()) return result;
  result.mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  if (values.size() > 1) {
    double sum_sq = 0.0;
    for (double v : values) sum_sq += (v - result.mean) * (v - result.mean);
    result.std = std::sqrt(sum_sq / (values.size() - 1));
  }
  return result;
}

std::vector<std::string> classesInOrder(const MissionReport& report) {
  std::vector<std::string> order = report.class_order;
  for (const TrialResult& trial : report.trials) {
    for (const auto& [name, unused] : trial.classes) {
      if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
    }
  }
  return order;
}

}  // namespace

std::string toJson(const MissionReport& report, int indent) {
  nlohmann::ordered_json root;
  root["scenario"] = report.scenario;
  if (!report.operator_mode.empty()) root["operator"] = report.operator_mode;
  root["seeds"] = nlohmann::ordered_json::array();
  root["trials"] = nlohmann::ordered_json::array();
  int placed = 0;
  int total = 0;
  std::vector<double> sim_times;
  std::map<std::string, std::vector<double>> class_times;
  std::map<std::string, std::pair<int, int>> class_counts;
  for (const TrialResult& trial : report.trials) {
    root["seeds"].push_back(trial.seed);
    nlohmann::ordered_json t;
    t["seed"] = trial.seed;
    t["sim_time_s"] = trial.sim_time_s;
    t["wall_time_s"] = trial.wall_time_s;
    t["operator_time_s"] = trial.operator_time_s;
    t["operator_requests"] = trial.operator_requests;
    t["operator_rejections"] = trial.operator_rejections;
    t["operator_faults"] = trial.operator_faults;
    t["operator_faults_accepted"] = trial.operator_faults_accepted;
    t["searches_ended_by_depth"] = trial.searches_ended_by_depth;
    t["self_init_attempts"] = trial.self_init_attempts;
    t["self_initialisations"] = trial.self_initialisations;
    t["operator_fallbacks"] = trial.operator_fallbacks;
    t["classes"] = nlohmann::ordered_json::object();
    for (const auto& [name, result] : trial.classes) {
      t["classes"][name] = {
          {"placed", result.placed}, {"total", result.total}, {"time_s", result.time_s}};
      class_counts[name].first += result.placed;
      class_counts[name].second += result.total;
      class_times[name].push_back(result.time_s);
      placed += result.placed;
      total += result.total;
    }
    t["parts"] = nlohmann::ordered_json::array();
    for (const PartResult& part : trial.parts) {
      t["parts"].push_back({{"id", part.id},
                            {"class", part.part_class},
                            {"outcome", part.outcome},
                            {"attempts", part.attempts},
                            {"failure_reason", part.failure_reason},
                            {"failure_attempt", part.failure_attempt},
                            {"time_s", part.time_s},
                            {"final_position_m", part.final_position_m}});
      // Which tree released it: only when a reload gave the trial more than one.
      if (!trial.tree_versions.empty()) t["parts"].back()["tree_version"] = part.tree_version;
    }
    if (!trial.tree_versions.empty()) {
      t["tree_versions"] = nlohmann::ordered_json::array();
      for (const TreeVersion& version : trial.tree_versions) {
        t["tree_versions"].push_back({{"version", version.version},
                                      {"from_sim_time_s", version.from_sim_time_s},
                                      {"source", version.source}});
      }
    }
    sim_times.push_back(trial.sim_time_s);
    root["trials"].push_back(std::move(t));
  }
  nlohmann::ordered_json summary;
  summary["placed"] = placed;
  summary["total"] = total;
  summary["success_rate"] = total > 0 ? static_cast<double>(placed) / total : 0.0;
  const MeanStd sim = meanStd(sim_times);
  summary["sim_time_s_mean"] = sim.mean;
  summary["sim_time_s_std"] = sim.std;
  summary["classes"] = nlohmann::ordered_json::object();
  for (const std::string& name : classesInOrder(report)) {
    const MeanStd time = meanStd(class_times[name]);
    summary["classes"][name] = {{"placed", class_counts[name].first},
                                {"total", class_counts[name].second},
                                {"time_s_mean", time.mean},
                                {"time_s_std", time.std}};
  }
  root["summary"] = std::move(summary);
  return root.dump(indent);
}

std::string formatResultsTable(const MissionReport& report) {
  std::string out;
  char line[256];
  const auto add = [&out, &line](int n) { out.append(line, std::min<int>(n, sizeof line - 1)); };
  add(std::snprintf(line, sizeof line, "scenario %s, %zu trial(s)%s%s\n", report.scenario.c_str(),
                    report.trials.size(), report.operator_mode.empty() ? "" : ", operator ",
                    report.operator_mode.c_str()));
  add(std::snprintf(line, sizeof line, "%-16s %8s %8s %9s %14s\n", "class", "placed", "total",
                    "success", "time (min)"));
  int placed_all = 0;
  int total_all = 0;
  for (const std::string& name : classesInOrder(report)) {
    int placed = 0;
    int total = 0;
    std::vector<double> times_min;
    for (const TrialResult& trial : report.trials) {
      auto it = trial.classes.find(name);
      if (it == trial.classes.end()) continue;
      placed += it->second.placed;
      total += it->second.total;
      times_min.push_back(it->second.time_s / 60.0);
    }
    placed_all += placed;
    total_all += total;
    const MeanStd time = meanStd(times_min);
    add(std::snprintf(line, sizeof line, "%-16s %8d %8d %8.1f%% %7.2f +- %4.2f\n", name.c_str(),
                      placed, total, total > 0 ? 100.0 * placed / total : 0.0, time.mean,
                      time.std));
  }
  std::vector<double> sim_min;
  for (const TrialResult& trial : report.trials) sim_min.push_back(trial.sim_time_s / 60.0);
  const MeanStd sim = meanStd(sim_min);
  add(std::snprintf(line, sizeof line, "%-16s %8d %8d %8.1f%% %7.2f +- %4.2f\n", "total",
                    placed_all, total_all, total_all > 0 ? 100.0 * placed_all / total_all : 0.0,
                    sim.mean, sim.std));
  add(std::snprintf(line, sizeof line, "\n%6s %10s %14s %9s %9s %9s %9s %9s %7s %9s\n", "seed",
                    "sim (min)", "operator (min)", "wall (s)", "self-init", "fallback", "requests",
                    "rejected", "faults", "let pass"));
  for (const TrialResult& trial : report.trials) {
    add(std::snprintf(line, sizeof line, "%6llu %10.2f %14.2f %9.1f %9d %9d %9d %9d %7d %9d\n",
                      static_cast<unsigned long long>(trial.seed), trial.sim_time_s / 60.0,
                      trial.operator_time_s / 60.0, trial.wall_time_s, trial.self_initialisations,
                      trial.operator_fallbacks, trial.operator_requests, trial.operator_rejections,
                      trial.operator_faults, trial.operator_faults_accepted));
  }
  return out;
}

}  // namespace evb::server
