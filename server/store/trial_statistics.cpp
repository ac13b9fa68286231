#include "server/store/trial_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace evb::server {
namespace {

using nlohmann::json;

std::string fieldOf(const StoredRun& run, const std::string& field) {
  if (field == "scenario") return run.record.scenario;
  if (field == "operator") return run.record.operator_mode;
  if (field == "source") return run.record.source;
  // Runs on the scenario's own tree (every run before tree variants) say so in one word.
  if (field == "tree") return run.record.tree.empty() ? "default" : run.record.tree;
  if (field == "faults") {
    char text[32];
    std::snprintf(text, sizeof(text), "%g", run.record.operator_fault_probability);
    return text;
  }
  return run.id;  // "run"
}

json spreadJson(const Spread& s) {
  return {{"n", s.n},           {"mean", s.mean}, {"std", s.std},
          {"median", s.median}, {"min", s.min},   {"max", s.max}};
}

json groupJson(const GroupStatistics& g) {
  json classes = json::object();
  for (const auto& [name, c] : g.classes) {
    classes[name] = {{"placed", c.placed},
                     {"total", c.total},
                     {"success_rate", c.total > 0 ? static_cast<double>(c.placed) / c.total : 0.0},
                     {"success_ci95", {c.success.low, c.success.high}},
                     {"time_s", spreadJson(c.time_s)}};
  }
  return {{"group", g.key},
          {"trials", g.trials},
          {"placed", g.placed},
          {"total", g.total},
          {"success_rate", g.total > 0 ? static_cast<double>(g.placed) / g.total : 0.0},
          {"success_ci95", {g.success.low, g.success.high}},
          {"trial_time_s", spreadJson(g.trial_time_s)},
          {"placed_part_time_s", spreadJson(g.part_time_s)},
          {"operator_requests", spreadJson(g.operator_requests)},
          {"classes", classes}};
}

}  // namespace

Interval wilsonInterval(int successes, int n, double z) {
  if (n <= 0) return {};
  const double nd = static_cast<double>(n);
  const double p = static_cast<double>(successes) / nd;
  const double z2 = z * z;
  const double denominator = 1.0 + z2 / nd;
  const double centre = (p + z2 / (2.0 * nd)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / nd + z2 / (4.0 * nd * nd)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

Spread spreadOf(std::vector<double> values) {
  Spread s;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  double squares = 0.0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.std = values.size() > 1 ? std::sqrt(squares / static_cast<double>(values.size() - 1)) : 0.0;
  const std::size_t mid = values.size() / 2;
  s.median = values.size() % 2 == 1 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
  s.min = values.front();
  s.max = values.back();
  return s;
}

const std::vector<std::string>& groupFields() {
  static const std::vector<std::string> fields = {"scenario", "operator", "tree",
                                                  "faults",   "source",   "run"};
  return fields;
}

std::vector<std::string> splitGroupFields(const std::string& text) {
  std::vector<std::string> fields;
  std::stringstream in(text);
  for (std::string field; std::getline(in, field, ',');) {
    if (!field.empty()) fields.push_back(field);
  }
  return fields;
}

json groupStatisticsJson(const std::vector<GroupStatistics>& groups) {
  json out = json::array();
  for (const GroupStatistics& g : groups) out.push_back(groupJson(g));
  return out;
}

std::vector<GroupStatistics> trialStatistics(const ResultsStore& store,
                                             const std::vector<std::string>& by) {
  for (const std::string& field : by) {
    if (std::find(groupFields().begin(), groupFields().end(), field) == groupFields().end()) {
      std::string names;
      for (const std::string& name : groupFields()) names += (names.empty() ? "" : ", ") + name;
      throw std::invalid_argument("cannot group by '" + field + "' (fields: " + names + ")");
    }
  }
  std::map<std::map<std::string, std::string>, GroupStatistics> groups;
  std::map<std::map<std::string, std::string>, std::vector<double>> part_times;
  std::map<std::map<std::string, std::string>, std::vector<double>> requests;
  std::vector<StoredRun> runs = store.listRuns(1 << 30);
  std::reverse(runs.begin(), runs.end());  // oldest first: groups appear in the order they ran
  std::vector<std::map<std::string, std::string>> order;
  for (const StoredRun& run : runs) {
    std::map<std::string, std::string> key;
    for (const std::string& field : by) key[field] = fieldOf(run, field);
    for (const StoredTrial& trial : store.trials(run.id)) {
      const json doc = json::parse(trial.json, nullptr, false);
      if (!doc.is_object()) continue;
      auto [it, inserted] = groups.try_emplace(key);
      if (inserted) order.push_back(key);
      GroupStatistics& g = it->second;
      g.key = key;
      ++g.trials;
      g.trial_times.push_back(doc.value("sim_time_s", 0.0));
      requests[key].push_back(doc.value("operator_requests", 0.0));
      // Read in place: value() would copy the trial's classes and parts.
      const auto classes = doc.find("classes");
      if (classes != doc.end() && classes->is_object()) {
        for (const auto& [name, figures] : classes->items()) {
          ClassStatistics& c = g.classes[name];
          c.placed += figures.value("placed", 0);
          c.total += figures.value("total", 0);
          c.times.push_back(figures.value("time_s", 0.0));
          g.placed += figures.value("placed", 0);
          g.total += figures.value("total", 0);
        }
      }
      const auto parts = doc.find("parts");
      if (parts != doc.end() && parts->is_array()) {
        std::vector<double>& times = part_times[key];
        for (const json& part : *parts) {
          const auto outcome = part.find("outcome");
          if (outcome != part.end() && *outcome == "placed")
            times.push_back(part.value("time_s", 0.0));
        }
      }
    }
  }
  std::vector<GroupStatistics> out;
  for (const auto& key : order) {
    GroupStatistics g = groups[key];
    g.success = wilsonInterval(g.placed, g.total);
    g.trial_time_s = spreadOf(g.trial_times);
    g.part_time_s = spreadOf(part_times[key]);
    g.operator_requests = spreadOf(requests[key]);
    for (auto& [name, c] : g.classes) {
      c.success = wilsonInterval(c.placed, c.total);
      c.time_s = spreadOf(c.times);
    }
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace evb::server
