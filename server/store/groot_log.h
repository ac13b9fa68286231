// A recorded run's tree transitions in the two log formats of BehaviorTree.CPP 4.x that Groot2
// replays: FileLogger2's `.btlog` and SqliteLogger's `.db3` (docs/bt.md, "Recorded runs in
// Groot2").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace evb::server {

/// One node of the logged tree: its BehaviorTree.CPP uid and full path.
struct GrootNode {
  std::uint16_t uid = 0;
  std::string full_path;
};

/// One status change. Statuses are BehaviorTree.CPP's codes: IDLE 0, RUNNING 1, SUCCESS 2,
/// FAILURE 3, SKIPPED 4.
struct GrootTransition {
  std::int64_t time_us = 0;  // since the log's start
  std::uint16_t uid = 0;
  std::uint8_t previous = 0;
  std::uint8_t status = 0;
};

/// What both formats hold: the tree as WriteTreeToXML writes it (with `_uid` and `_fullpath`),
/// its nodes, the wall-clock start and the transitions, oldest first.
struct GrootLog {
  std::string tree_xml;
  std::vector<GrootNode> nodes;
  std::int64_t start_unix_us = 0;
  std::vector<GrootTransition> transitions;
};

/// Writes FileLogger2's format to `path` (replacing it). Throws StoreError naming the file.
void writeBtlog(const GrootLog& log, const std::string& path);

/// Writes SqliteLogger's database to `path` (replacing it) as one session. Throws StoreError
/// naming the file.
void writeDb3(const GrootLog& log, const std::string& path);

}  // namespace evb::server
