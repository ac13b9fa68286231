// Statistics over the trials of a results store, grouped by what the runs were started with: the
// paper-style table of `evbsort report` (success rate with its 95% Wilson interval, times per trial
// and per part, operator requests) and the samples its plots draw.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/store/results_store.h"

namespace evb::server {

/// A binomial proportion's confidence interval.
struct Interval {
  double low = 0.0;
  double high = 0.0;
};
/// Wilson's score interval for `successes` of `n` (z = 1.96: 95%); {0, 0} for n = 0. Unlike the
/// normal approximation it stays inside [0, 1] and is not empty at 0 or n successes, which is what
/// a table of mostly perfect trials needs.
Interval wilsonInterval(int successes, int n, double z = 1.96);

/// Mean, sample standard deviation (n - 1), median, min and max of a sample.
struct Spread {
  int n = 0;
  double mean = 0.0;
  double std = 0.0;
  double median = 0.0;
  double min = 0.0;
  double max = 0.0;
};
Spread spreadOf(std::vector<double> values);

struct ClassStatistics {
  int placed = 0;
  int total = 0;
  Interval success;           // of placed / total
  std::vector<double> times;  // the class's subtree time per trial (s)
  Spread time_s;
};

struct GroupStatistics {
  std::map<std::string, std::string> key;  // group field -> value ("scenario" -> "case_a")
  int trials = 0;
  int placed = 0;
  int total = 0;
  Interval success;
  std::vector<double> trial_times;  // sim time per trial (s)
  Spread trial_time_s;
  Spread part_time_s;        // of every placed part
  Spread operator_requests;  // per trial
  std::map<std::string, ClassStatistics> classes;
};

/// The fields trials can be grouped by.
const std::vector<std::string>& groupFields();
/// "scenario,operator" -> {"scenario", "operator"} (empty items dropped; "" gives one group).
std::vector<std::string> splitGroupFields(const std::string& text);

/// Every ended trial of the store, grouped by `by` (fields of groupFields(); none: one group).
/// Throws std::invalid_argument naming an unknown field.
std::vector<GroupStatistics> trialStatistics(const ResultsStore& store,
                                             const std::vector<std::string>& by);

/// The groups as JSON, one object each: `group` (field -> value), `trials`, `placed`, `total`,
/// `success_rate`, `success_ci95` [low, high], `trial_time_s`, `placed_part_time_s` and
/// `operator_requests` ({n, mean, std, median, min, max}) and `classes` (name -> placed, total,
/// success_rate, success_ci95, time_s). What `evbsort report --json` prints and
/// `GET /api/report` answers (docs/report.md, docs/api.md).
nlohmann::json groupStatisticsJson(const std::vector<GroupStatistics>& groups);

}  // namespace evb::server
