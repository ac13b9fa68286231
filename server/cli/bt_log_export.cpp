// Rebuilds the tree of a stored run from its scenario and turns the run's "status" events into
// BehaviorTree.CPP transitions. Our engine numbers nodes as BehaviorTree.CPP's XMLParser does
// (depth-first, in creation order, a SubTree node before its body, from 1), so an event's uid
// is BehaviorTree.CPP's uid; each event's path is checked against the rebuilt tree, which
// catches a tree file edited since the run.
#include "server/cli/bt_log_export.h"

#include <cmath>
#include <ctime>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "bt/factory.h"
#include "bt/skills/skills.h"
#include "bt/tree.h"
#include "server/cli/scenario_generator.h"
#include "server/mission/groot_tree.h"
#include "server/store/results_store.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

std::uint8_t statusCode(const std::string& text) {
  static const std::map<std::string, std::uint8_t> kCodes = {
      {"IDLE", 0}, {"RUNNING", 1}, {"SUCCESS", 2}, {"FAILURE", 3}, {"SKIPPED", 4}};
  const auto it = kCodes.find(text);
  return it != kCodes.end() ? it->second : 0xff;
}

// The store's ISO 8601 UTC creation time as Unix microseconds (0 if it does not read).
std::int64_t unixMicroseconds(const std::string& iso) {
  std::tm tm{};
  std::istringstream in(iso);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%SZ");
  if (in.fail()) return 0;
  return static_cast<std::int64_t>(timegm(&tm)) * 1000000;
}

struct LoadedTree {
  bt::Factory factory;
  bt::Tree tree;
  std::string file;
};

void loadTree(LoadedTree& loaded, const std::string& run_id, const std::string& scenario_name,
              const std::string& source_root) {
  sim::Scenario scenario;
  try {
    // A run of gen:S recorded its layout by that name; it is generated again to find the tree.
    scenario = sim::loadScenario(
        sim::scenarioPath(scenarioFileFor(scenario_name, source_root), source_root),
        source_root + "/assets");
  } catch (const std::exception& e) {
    throw ExportError("run " + run_id + ": its scenario '" + scenario_name +
                      "' no longer loads: " + e.what());
  }
  loaded.file = scenario.tree_file;
  try {
    // As the run builds it: the skills registered (for their models; nothing is ticked), the
    // scenario's main tree.
    skills::registerSkills(loaded.factory, nullptr);
    const std::string main_id = loaded.factory.registerBehaviorTreeFromFile(scenario.tree_file);
    loaded.tree = loaded.factory.createTree(main_id.empty() ? "SortBattery" : main_id);
  } catch (const std::exception& e) {
    throw ExportError("run " + run_id + ": the tree file " + scenario.tree_file +
                      " no longer loads: " + e.what());
  }
}

}  // namespace

std::vector<GrootNode> grootNodes(const bt::Tree& tree) {
  const std::vector<std::string> paths = mission::grootFullPaths(tree);
  std::vector<GrootNode> nodes;
  for (const auto& node : tree.nodes()) nodes.push_back({node->uid(), paths.at(node->uid() - 1)});
  return nodes;
}

GrootLog recordedGrootLog(const ResultsStore& store, const std::string& run_id,
                          std::optional<int> trial, const std::string& source_root) {
  const std::optional<StoredRun> run = store.run(run_id);
  if (!run) throw ExportError("no run '" + run_id + "' in " + store.path());

  std::map<int, std::vector<StoredEvent>> status_events;  // by trial
  // A tree reload that took over ends what the rebuilt tree describes: the log covers the tree
  // the trial started with.
  std::set<int> reloaded;
  for (std::uint64_t after = 0;;) {
    const std::vector<StoredEvent> page = store.events(run_id, after, 1000);
    if (page.empty()) break;
    for (const StoredEvent& event : page) {
      if (event.type == "tree" && event.json.find("\"active\"") != std::string::npos) {
        reloaded.insert(event.trial);
      }
      if (event.type == "status" && !reloaded.contains(event.trial)) {
        status_events[event.trial].push_back(event);
      }
    }
    after = page.back().sequence;
  }
  if (status_events.empty()) {
    throw ExportError("run " + run_id + " in " + store.path() +
                      " has no tree status events (nothing to replay)");
  }
  const int chosen = trial.value_or(status_events.begin()->first);
  const auto events = status_events.find(chosen);
  if (events == status_events.end()) {
    std::string trials;
    for (const auto& [t, list] : status_events)
      trials += (trials.empty() ? "" : ", ") + std::to_string(t);
    throw ExportError("run " + run_id + " has no tree status events in trial " +
                      std::to_string(chosen) + " (trials with events: " + trials + ")");
  }

  LoadedTree loaded;
  loadTree(loaded, run_id, run->record.scenario, source_root);

  GrootLog log;
  log.tree_xml = mission::grootTreeXml(loaded.tree, loaded.factory);
  log.nodes = grootNodes(loaded.tree);
  log.start_unix_us = unixMicroseconds(run->created_at);
  const std::size_t node_count = loaded.tree.nodes().size();
  for (const StoredEvent& event : events->second) {
    const std::string where = "run " + run_id + ", event " + std::to_string(event.sequence);
    const nlohmann::json payload = nlohmann::json::parse(event.json, nullptr, false);
    if (!payload.is_object() || !payload.value("uid", nlohmann::json()).is_number_unsigned()) {
      throw ExportError(where + ": a status event without a node uid: " + event.json);
    }
    const std::uint64_t uid = payload["uid"].get<std::uint64_t>();
    const std::string path = payload.value("path", std::string());
    if (uid == 0 || uid > node_count) {
      throw ExportError(where + ": node uid " + std::to_string(uid) + " ('" + path +
                        "') is not in the tree of " + loaded.file + " (" +
                        std::to_string(node_count) + " nodes): the file changed since the run");
    }
    const bt::TreeNode& node = *loaded.tree.nodes()[uid - 1];
    if (!path.empty() && path != node.fullPath()) {
      throw ExportError(where + ": node uid " + std::to_string(uid) + " was '" + path + "', in " +
                        loaded.file + " it is '" + node.fullPath() +
                        "': the file changed since the run");
    }
    GrootTransition t;
    t.uid = static_cast<std::uint16_t>(uid);
    t.status = statusCode(payload.value("status", std::string()));
    t.previous = statusCode(payload.value("prev", std::string("IDLE")));
    if (t.status == 0xff || t.previous == 0xff) {
      throw ExportError(where + ": an unknown node status in " + event.json);
    }
    // Simulated time since the trial began; the events are in order, so it never goes back.
    t.time_us = std::llround(event.sim_time_s * 1e6);
    if (!log.transitions.empty()) t.time_us = std::max(t.time_us, log.transitions.back().time_us);
    log.transitions.push_back(t);
  }
  return log;
}

}  // namespace evb::server
