// The results store: runs, trials, parts and the tree's event log in one SQLite file (WAL), written
// as a run goes so that a killed process loses at most the events not yet flushed.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace evb::server {

/// A failure of the store (cannot open, corrupt file, SQL error); the message names the file.
struct StoreError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// What a run was started with (one row of `runs`).
struct RunRecord {
  std::string scenario;
  std::vector<std::uint64_t> seeds;  // one per trial; a server run has one
  std::string operator_mode;         // "web" | "auto"
  double realtime_factor = 0.0;
  double operator_fault_probability = 0.0;
  std::string source;  // "serve" | "run" (headless command line) | "campaign"
  std::string tree;    // the tree variant the trials ran ("" = each scenario's own tree)
};

/// A run as the store knows it: its record plus its latest progress.
struct StoredRun {
  std::string id;
  RunRecord record;
  std::string status;      // created | running | paused | finished | stopped | failed | interrupted
  std::string created_at;  // ISO 8601 UTC
  std::string finished_at;  // empty while it goes on
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  int parts_placed = 0;
  int parts_total = 0;
  int trials = 0;       // trials recorded so far
  std::string failure;  // why it failed, when status is failed
  // Over every part recorded: the ended trials and one going on or interrupted (parts_placed /
  // parts_total and sim_time_s are the latest trial's); the sim time mean is the ended trials'.
  int trials_placed = 0;
  int trials_total = 0;
  double trials_sim_time_s_mean = 0.0;
};

/// One event of a run's log (tree status changes, operator requests, log lines).
struct StoredEvent {
  std::uint64_t sequence = 0;
  int trial = 0;
  double sim_time_s = 0.0;
  std::string type;
  std::string json;  // the payload, a JSON object
};

/// A part's outcome in one trial.
struct StoredPart {
  int trial = 0;
  std::string part_id;
  std::string part_class;
  std::string outcome;  // placed | wrong_bin | dropped | not_grasped | not_detected | ...
  int attempts = 0;
  double time_s = 0.0;
  std::string failure_reason{};  // why its last attempt failed ("" when placed)
  int failure_attempt = 0;       // the grasp attempts made by then
};

/// One ended trial as recorded: its number in the run (from 1), its `trials[i]` report JSON and
/// the seed that JSON names (0 when it names none).
struct StoredTrial {
  int trial = 0;
  std::string json;
  std::uint64_t seed = 0;
};

/// The version of the store's tables this build writes (SQLite's user_version). Version 1 is a
/// store of earlier builds (no version set, no `tree` column); 2 added the run's tree variant.
inline constexpr int kStoreSchemaVersion = 2;

/// How a store is opened. Read-only leaves the file as it is (no schema update, no runs marked as
/// interrupted), for reading a store another process may still be writing (a merge's sources).
/// Scratch is a new file that nothing reads until its writer renames it into place (a merge's
/// result): no journal on disk and no syncs, so a big copy writes its pages once; a crash leaves
/// a file to throw away. Every later read-write open turns the file into an ordinary store.
enum class StoreAccess { kReadWrite, kReadOnly, kScratch };

/// The SQLite results store. Thread-safe (one connection behind a mutex). Guarantees: every call
/// that returns has committed its rows; past runs are listed after a restart; runs that were still
/// going when their process died are reported as `interrupted`.
class ResultsStore {
 public:
  /// Opens (creating if needed) the store at `path`; ":memory:" gives a private in-memory store.
  /// Marks runs left unfinished by a previous process as interrupted. Throws StoreError, also for
  /// a read-write open of a file a newer build wrote (schema version above kStoreSchemaVersion).
  /// A read-only open reads older versions as they are (missing fields read as empty).
  explicit ResultsStore(const std::string& path, StoreAccess access = StoreAccess::kReadWrite);
  ~ResultsStore();
  ResultsStore(const ResultsStore&) = delete;
  ResultsStore& operator=(const ResultsStore&) = delete;

  const std::string& path() const;
  /// The schema version of the file as opened (a read-write open upgrades an older file first).
  int schemaVersion() const;

  /// Inserts a new run with status "created"; returns its id ("1", "2", ...; never reused).
  std::string beginRun(const RunRecord& record);
  /// Updates the run's live progress (status and figures).
  void updateProgress(const std::string& run_id, const std::string& status, double sim_time_s,
                      double wall_time_s, int parts_placed, int parts_total);
  /// Appends events in one transaction; events with a sequence already stored are ignored.
  void appendEvents(const std::string& run_id, const std::vector<StoredEvent>& events);
  /// Records (or replaces) one part's outcome as soon as it is final.
  void recordPart(const std::string& run_id, const StoredPart& part);
  /// Records one trial of the report JSON (`trials[i]` of docs/report.md), with its parts.
  void recordTrial(const std::string& run_id, int trial, const std::string& trial_json);
  /// Ends the run: final status, the whole report JSON (may be empty), the failure reason if any.
  void finishRun(const std::string& run_id, const std::string& status,
                 const std::string& report_json, const std::string& failure = "");
  /// Copies ended trials of run `source_run_id` of the store file `source` into run `run_id` of
  /// this store, in one transaction: each trial's row, its parts and its events (their sequences
  /// kept), renumbered by `numbers` (source trial -> trial here). The rows go from file to file
  /// inside SQLite (ATTACH), as a merge copies millions of events. Throws StoreError, also for an
  /// in-memory source.
  void copyTrials(const ResultsStore& source, const std::string& source_run_id,
                  const std::string& run_id, const std::vector<std::pair<int, int>>& numbers);
  /// Removes a run and everything recorded for it (a run whose creation failed).
  void deleteRun(const std::string& run_id);

  /// True when the file's tables are exactly the ones this build writes (schema version and the
  /// SQL of every table and index), so that its pages can be taken over as they are.
  bool hasCurrentTables() const;
  /// Replaces everything in this store by a page-for-page copy of `source` (SQLite's online
  /// backup: one consistent snapshot, also of a store another process is writing). A merge into
  /// a new store uses it to take a whole source over at file-copy speed instead of row by row,
  /// then trims it (keepOnly). Throws StoreError.
  void replaceWithCopyOf(const ResultsStore& source);
  /// Rewrites run `run_id`'s row as beginRun writes a new one for `record` (created now, status
  /// created, no progress, failure or report), keeping its trials, parts and events.
  void restartRun(const std::string& run_id, const RunRecord& record);
  /// Keeps runs 1..trials.size(), run i with its trials 1..trials[i - 1] and their parts and
  /// events, and deletes every other run, trial, part and event; the next run's id follows the
  /// last one kept, as if only these had been written. One transaction.
  void keepOnly(const std::vector<int>& trials);

  /// Newest first, at most `limit`.
  std::vector<StoredRun> listRuns(int limit = 200) const;
  std::optional<StoredRun> run(const std::string& run_id) const;
  /// The stored report; for a run without a final report, one built from its recorded trials and
  /// parts. nullopt for an unknown id.
  std::optional<std::string> runReport(const std::string& run_id) const;
  std::vector<StoredPart> parts(const std::string& run_id) const;
  /// The run's ended trials, in order (a trial cut short has parts but no row here).
  std::vector<StoredTrial> trials(const std::string& run_id) const;
  /// Events with sequence > after_sequence, oldest first, at most `limit`.
  std::vector<StoredEvent> events(const std::string& run_id, std::uint64_t after_sequence = 0,
                                  int limit = 1000) const;
  std::int64_t eventCount(const std::string& run_id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Builds the report's `summary` (docs/report.md) from its `trials`; used by the store and by
/// `evbsort run`. Input and output are JSON text.
std::string summarizeReport(const std::string& report_json);

}  // namespace evb::server
