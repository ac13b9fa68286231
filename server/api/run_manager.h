// The server's runs: creates each Run with an id from the results store, relays its events to
// SSE clients and to the store, records its progress and report, and keeps recent runs in memory.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/api/trial_recorder.h"
#include "server/mission/run.h"
#include "server/store/results_store.h"

namespace evb::server {

/// A bounded, ordered buffer of one run's events that many readers (SSE clients) wait on.
/// Sequence numbers start at 1 and never repeat; the oldest events are dropped past `capacity`.
class EventHub {
 public:
  explicit EventHub(std::size_t capacity = 4096);
  /// Appends an event and wakes the readers; returns its sequence number.
  std::uint64_t publish(const std::string& type, double sim_time_s, const std::string& json);
  /// The events with sequence > after, waiting up to `timeout` for the first one. `closed` is set
  /// when the hub is closed and nothing after `after` is left.
  std::vector<RunEvent> waitAfter(std::uint64_t after, std::chrono::milliseconds timeout,
                                  bool& closed) const;
  /// No more events will come (the run ended); readers drain and stop.
  void close();
  bool closed() const;
  std::uint64_t lastSequence() const;

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::deque<RunEvent> events_;
  std::uint64_t last_sequence_ = 0;
  bool closed_ = false;
};

/// A run the server holds in memory: the Run, its event hub, the operator's last tracking outcome.
struct LiveRun {
  LiveRun(std::string run_id, std::shared_ptr<Run> live_run)
      : id(std::move(run_id)), run(std::move(live_run)) {}
  std::string id;
  std::shared_ptr<Run> run;
  EventHub hub;
  int listener = -1;

  /// The last answer to the operator's clicks (for the overlay), guarded by `mutex`.
  void setOutcome(TrackingOutcome outcome);
  std::optional<TrackingOutcome> outcome() const;
  /// The state JSON of the latest snapshot, rebuilt only when the snapshot changed.
  std::shared_ptr<const std::string> stateText() const;

  // Bookkeeping of the manager's housekeeping thread.
  std::atomic<bool> finalized{false};
  std::unique_ptr<TrialRecorder> recorder;  // a server run is one trial

 private:
  mutable std::mutex mutex_;
  std::optional<TrackingOutcome> outcome_;
  mutable std::shared_ptr<const RunSnapshot> cached_snapshot_;
  mutable std::shared_ptr<const CameraImage> cached_camera_;
  mutable std::shared_ptr<const std::string> cached_state_;
};

/// Thrown by RunManager::create when the configured number of active runs is reached (409).
struct RunLimitError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Owns the server's runs. Thread-safe. Guarantees: every run it creates has a row in the store
/// before it starts; its events reach the store within `flush_period` (and on its end); its report
/// is stored when it ends; on destruction every run is stopped and recorded.
class RunManager {
 public:
  struct Options {
    std::string source_root;
    int max_active_runs = 4;  // created, running or paused at once (a 2-core machine)
    int max_kept_runs = 8;    // ended runs kept in memory (camera, state) besides active ones
    std::chrono::milliseconds flush_period{200};
    // Groot2 live monitoring: the n-th run this manager creates (n from 0) publishes on
    // groot2_port + 2 n (and the port after it), on groot2_host; off when unset.
    std::optional<int> groot2_port{};
    std::string groot2_host = "127.0.0.1";
  };

  RunManager(Options options, ResultsStore& store);
  ~RunManager();
  RunManager(const RunManager&) = delete;
  RunManager& operator=(const RunManager&) = delete;

  /// Creates and starts a run; returns its id. Throws RunLimitError, sim::ScenarioError (a bad
  /// scenario) or what the Run's constructor throws (mission::Groot2PortError: port in use).
  std::string create(RunConfig config);
  /// The run if it is held in memory, else null (unknown or only in the store).
  std::shared_ptr<LiveRun> live(const std::string& id) const;
  /// Runs from the store (newest first), their live figures refreshed from the snapshot.
  std::vector<StoredRun> list(int limit = 200) const;
  std::optional<StoredRun> info(const std::string& id) const;
  ResultsStore& store() { return store_; }
  const Options& options() const { return options_; }
  /// Stops every run, waits for them and records them (also done by the destructor).
  void shutdown();

 private:
  struct QueuedEvent {
    std::string run_id;
    StoredEvent event;
  };
  void housekeeping();
  void flushEvents();
  void refresh(LiveRun& live_run);
  void finalize(LiveRun& live_run);
  StoredRun withLive(StoredRun row) const;

  Options options_;
  ResultsStore& store_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<LiveRun>> runs_;
  std::vector<std::string> ended_order_;  // finalized runs, oldest first (for eviction)
  int creating_ = 0;
  int groot2_runs_ = 0;  // runs given a Groot2 port so far

  std::mutex queue_mutex_;
  std::vector<QueuedEvent> queue_;

  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  bool shut_down_ = false;
  std::thread housekeeper_;
};

}  // namespace evb::server
