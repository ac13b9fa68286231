// The results of mission trials as the paper reports them (its Tables 1 and 2): per class, parts
// placed, success rate and collection time; the report JSON (docs/report.md).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace evb::server {

/// What became of one part at the end of a trial.
struct PartResult {
  std::string id;          // "battery_module_3"
  std::string part_class;  // "battery_module"
  std::string outcome;     // placed | wrong_bin | dropped | not_grasped | not_detected | ...
  int attempts = 0;
  double time_s = 0.0;  // sim time from its detection request to its release (0 if never)
  std::array<double, 3> final_position_m{};  // where the part lies at the end (truth), W frame
  std::string failure_reason{};  // why its last attempt failed ("" when placed or nothing known)
  int failure_attempt = 0;       // the grasp attempts made by then (0: before any grasp)
  int tree_version = 0;          // the tree version that released it (0: not released)
};

/// Which tree the run ticked from when: version 1 is the one it started with, each reload that
/// took effect the next.
struct TreeVersion {
  int version = 1;
  double from_sim_time_s = 0.0;
  std::string source;  // "scenario", "variant", "posted" or "watched file"
};

/// The parts of one class in one trial.
struct ClassResult {
  int placed = 0;
  int total = 0;
  double time_s = 0.0;  // sim time spent in the class's subtree
};

/// One headless trial (one seed).
struct TrialResult {
  std::uint64_t seed = 0;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double operator_time_s = 0.0;
  int operator_requests = 0;
  int operator_rejections = 0;       // answers the quality gate rejected (asked again)
  int operator_faults = 0;           // wrong answers the simulated operator gave
  int operator_faults_accepted = 0;  // of those, let through by the quality gate
  int searches_ended_by_depth = 0;   // searches ended by the depth image, without the operator
  int self_init_attempts = 0;        // searches where the robot tried to initialise by itself
  int self_initialisations = 0;      // of those, detections it made by itself (assist: accepted)
  int operator_fallbacks = 0;        // of those, where it found nothing and asked a person
  std::map<std::string, ClassResult> classes;
  std::vector<PartResult> parts;
  // The trees the trial ticked, when a reload replaced the first (else empty: one tree).
  std::vector<TreeVersion> tree_versions;
};

/// All trials of one `evbsort run` (or one server run).
struct MissionReport {
  std::string scenario;
  std::string operator_mode;             // none | sim | web | assist
  std::vector<std::string> class_order;  // the collection order, for printing
  std::vector<TrialResult> trials;
};

/// The report JSON of docs/report.md (with the summary computed from the trials).
std::string toJson(const MissionReport& report, int indent = 2);

/// The results table, one row per class in collection order, then the totals and per-trial times.
std::string formatResultsTable(const MissionReport& report);

}  // namespace evb::server
