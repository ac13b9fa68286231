// A recorded run's tree transitions as a BehaviorTree.CPP log that Groot2 replays: the tree the
// run used, rebuilt from its scenario, named and numbered as BehaviorTree.CPP names it.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/store/groot_log.h"

namespace evb::bt {
class Tree;
}  // namespace evb::bt

namespace evb::server {

class ResultsStore;

/// Why a run cannot be exported (unknown run, no status events, a tree that no longer loads or
/// no longer matches the events); the message names the run, trial, file or event.
struct ExportError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Every node by uid (index uid - 1) with the full path BehaviorTree.CPP gives it:
/// "<subtree instance>/<name>", with "::<uid>" when the name is the node's ID (grootFullPaths).
std::vector<GrootNode> grootNodes(const bt::Tree& tree);

/// The log of one trial of a stored run: `trial`, or the first trial with status events.
/// Throws ExportError.
GrootLog recordedGrootLog(const ResultsStore& store, const std::string& run_id,
                          std::optional<int> trial, const std::string& source_root);

}  // namespace evb::server
