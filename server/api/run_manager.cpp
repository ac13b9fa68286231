// RunManager and EventHub (see run_manager.h).
#include "server/api/run_manager.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>

#include "server/api/api.h"

namespace evb::server {
namespace {

using nlohmann::json;

bool isActive(RunStatus status) {
  return status == RunStatus::kCreated || status == RunStatus::kRunning ||
         status == RunStatus::kPaused;
}

std::shared_ptr<spdlog::logger> logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    std::shared_ptr<spdlog::logger> existing = spdlog::get("server");
    return existing ? existing : spdlog::default_logger()->clone("server");
  }();
  return instance;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
EventHub::EventHub(std::size_t capacity) : capacity_(std::max<std::size_t>(capacity, 1)) {}

std::uint64_t EventHub::publish(const std::string& type, double sim_time_s,
                                const std::string& json) {
  std::uint64_t sequence = 0;
  {
    std::lock_guard lock(mutex_);
    sequence = ++last_sequence_;
    events_.push_back(RunEvent{sequence, sim_time_s, type, json});
    while (events_.size() > capacity_) events_.pop_front();
  }
  changed_.notify_all();
  return sequence;
}

std::vector<RunEvent> EventHub::waitAfter(std::uint64_t after, std::chrono::milliseconds timeout,
                                          bool& closed) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return last_sequence_ > after || closed_; });
  std::vector<RunEvent> result;
  for (const RunEvent& event : events_) {
    if (event.sequence > after) result.push_back(event);
  }
  closed = closed_ && result.empty();
  return result;
}

void EventHub::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

bool EventHub::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::uint64_t EventHub::lastSequence() const {
  std::lock_guard lock(mutex_);
  return last_sequence_;
}

// ---------------------------------------------------------------------------------------------
void LiveRun::setOutcome(TrackingOutcome outcome) {
  std::lock_guard lock(mutex_);
  outcome_ = std::move(outcome);
}

std::optional<TrackingOutcome> LiveRun::outcome() const {
  std::lock_guard lock(mutex_);
  return outcome_;
}

std::shared_ptr<const std::string> LiveRun::stateText() const {
  std::shared_ptr<const RunSnapshot> snapshot = run->snapshot();
  std::shared_ptr<const CameraImage> camera = run->camera();
  std::lock_guard lock(mutex_);
  if (!cached_state_ || snapshot != cached_snapshot_ || camera != cached_camera_) {
    // Ten clients polling at 10 Hz ask for the same snapshot many times: serialise it once.
    nlohmann::json state = snapshot ? stateJson(*snapshot) : nlohmann::json::object();
    state["camera"] = camera ? cameraJson(*camera) : nlohmann::json(nullptr);
    cached_state_ = std::make_shared<const std::string>(dumpJson(state));
    cached_snapshot_ = snapshot;
    cached_camera_ = camera;
  }
  return cached_state_;
}

// ---------------------------------------------------------------------------------------------
RunManager::RunManager(Options options, ResultsStore& store)
    : options_(std::move(options)), store_(store) {
  housekeeper_ = std::thread([this] { housekeeping(); });
}

RunManager::~RunManager() { shutdown(); }

std::string RunManager::create(RunConfig config) {
  {
    std::lock_guard lock(mutex_);
    int active = creating_;
    for (const auto& [id, live_run] : runs_) {
      if (!live_run->finalized) ++active;
    }
    if (active >= options_.max_active_runs) {
      throw RunLimitError("at most " + std::to_string(options_.max_active_runs) +
                          " runs may be active at once; stop one first");
    }
    ++creating_;
    if (options_.groot2_port) {
      // A port pair per run, never reused while the server lives: a kept (ended) run still
      // answers Groot2 on its own.
      const int port = *options_.groot2_port + 2 * groot2_runs_;
      if (port > 65534) {
        --creating_;
        throw RunLimitError("no Groot2 port left above " + std::to_string(*options_.groot2_port) +
                            " for another run; restart the server");
      }
      ++groot2_runs_;
      config.groot2_port = port;
      config.groot2_host = options_.groot2_host;
    }
  }
  struct CreatingGuard {
    RunManager* manager;
    ~CreatingGuard() {
      std::lock_guard lock(manager->mutex_);
      --manager->creating_;
    }
  } guard{this};

  if (config.source_root.empty()) config.source_root = options_.source_root;
  RunRecord record;
  record.scenario = config.scenario;
  record.seeds = {config.seed};
  record.operator_mode = std::string(mission::toString(config.operator_mode));
  record.realtime_factor = config.realtime_factor;
  record.operator_fault_probability = config.operator_fault_probability;
  record.source = "serve";
  const std::string id = store_.beginRun(record);

  std::shared_ptr<LiveRun> live_run;
  try {
    // Building the world may take a while: done outside the lock so other requests go on.
    live_run = std::make_shared<LiveRun>(id, std::make_shared<Run>(id, config));
    live_run->recorder = std::make_unique<TrialRecorder>(store_, id, 1);
  } catch (...) {
    store_.deleteRun(id);
    throw;
  }
  LiveRun* raw = live_run.get();
  live_run->listener = live_run->run->addEventListener([this, raw](const RunEvent& event) {
    // On the run thread: queue and return. A server run is the run's only trial, number 1.
    const std::uint64_t sequence = raw->hub.publish(event.type, event.sim_time_s, event.json);
    std::lock_guard lock(queue_mutex_);
    queue_.push_back(
        QueuedEvent{raw->id, StoredEvent{sequence, 1, event.sim_time_s, event.type, event.json}});
  });
  {
    std::lock_guard lock(mutex_);
    runs_[id] = live_run;
  }
  live_run->run->start();
  logger()->info("run {} started: scenario {}, seed {}, operator {}", id, config.scenario,
                 config.seed, record.operator_mode);
  wake_.notify_all();
  return id;
}

std::shared_ptr<LiveRun> RunManager::live(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto found = runs_.find(id);
  return found == runs_.end() ? nullptr : found->second;
}

StoredRun RunManager::withLive(StoredRun row) const {
  std::shared_ptr<LiveRun> live_run = live(row.id);
  if (!live_run) return row;
  if (std::shared_ptr<const RunSnapshot> snapshot = live_run->run->snapshot()) {
    if (!live_run->finalized) row.status = toString(snapshot->status);
    row.sim_time_s = snapshot->sim_time_s;
    row.wall_time_s = snapshot->wall_time_s;
    row.parts_placed = snapshot->parts_placed;
    row.parts_total = snapshot->parts_total;
    if (snapshot->failure) row.failure = *snapshot->failure;
  }
  return row;
}

std::vector<StoredRun> RunManager::list(int limit) const {
  std::vector<StoredRun> rows = store_.listRuns(limit);
  for (StoredRun& row : rows) row = withLive(std::move(row));
  return rows;
}

std::optional<StoredRun> RunManager::info(const std::string& id) const {
  std::optional<StoredRun> row = store_.run(id);
  if (!row) return std::nullopt;
  return withLive(std::move(*row));
}

void RunManager::flushEvents() {
  std::vector<QueuedEvent> batch;
  {
    std::lock_guard lock(queue_mutex_);
    batch.swap(queue_);
  }
  if (batch.empty()) return;
  std::map<std::string, std::vector<StoredEvent>> by_run;
  for (QueuedEvent& queued : batch) by_run[queued.run_id].push_back(std::move(queued.event));
  for (const auto& [run_id, events] : by_run) store_.appendEvents(run_id, events);
}

void RunManager::refresh(LiveRun& live_run) {
  std::shared_ptr<const RunSnapshot> snapshot = live_run.run->snapshot();
  if (!snapshot) return;
  live_run.recorder->observe(*snapshot);
  if (!isActive(snapshot->status)) finalize(live_run);
}

void RunManager::finalize(LiveRun& live_run) {
  if (live_run.finalized) return;
  live_run.run->wait();
  flushEvents();
  std::shared_ptr<const RunSnapshot> snapshot = live_run.run->snapshot();
  const std::string status = snapshot ? toString(snapshot->status) : "failed";
  std::string report;
  std::string failure = snapshot && snapshot->failure ? *snapshot->failure : "";
  try {
    report = live_run.run->reportJson();
    json doc = json::parse(report);
    if (doc.contains("trials") && doc["trials"].is_array()) {
      for (const json& trial : doc["trials"]) live_run.recorder->finish(trial.dump());
    }
    if (!doc.contains("summary")) report = summarizeReport(report);
  } catch (const std::exception& error) {
    logger()->error("run {}: cannot record its report: {}", live_run.id, error.what());
    if (failure.empty()) failure = std::string("report: ") + error.what();
  }
  if (snapshot) {
    store_.updateProgress(live_run.id, status, snapshot->sim_time_s, snapshot->wall_time_s,
                          snapshot->parts_placed, snapshot->parts_total);
  }
  store_.finishRun(live_run.id, status, report, failure);
  live_run.finalized = true;
  live_run.hub.publish("run", snapshot ? snapshot->sim_time_s : 0.0,
                       json{{"status", status}, {"ended", true}}.dump());
  live_run.hub.close();
  logger()->info("run {} ended: {}", live_run.id, status);
  std::lock_guard lock(mutex_);
  ended_order_.push_back(live_run.id);
}

void RunManager::housekeeping() {
  for (;;) {
    {
      std::unique_lock lock(wake_mutex_);
      wake_.wait_for(lock, options_.flush_period, [this] { return stopping_; });
      if (stopping_) break;
    }
    try {
      flushEvents();
      std::vector<std::shared_ptr<LiveRun>> runs;
      {
        std::lock_guard lock(mutex_);
        for (const auto& [id, live_run] : runs_) runs.push_back(live_run);
      }
      for (const std::shared_ptr<LiveRun>& live_run : runs) refresh(*live_run);
      // Keep the newest ended runs in memory (their last camera frame and state stay viewable).
      std::vector<std::shared_ptr<LiveRun>> evicted;
      {
        std::lock_guard lock(mutex_);
        while (static_cast<int>(ended_order_.size()) > options_.max_kept_runs) {
          auto found = runs_.find(ended_order_.front());
          if (found != runs_.end()) {
            evicted.push_back(found->second);
            runs_.erase(found);
          }
          ended_order_.erase(ended_order_.begin());
        }
      }
      for (const std::shared_ptr<LiveRun>& live_run : evicted) {
        live_run->run->removeEventListener(live_run->listener);
      }
    } catch (const std::exception& error) {
      logger()->error("run housekeeping: {}", error.what());
    }
  }
}

void RunManager::shutdown() {
  {
    std::lock_guard lock(wake_mutex_);
    if (shut_down_) return;
    shut_down_ = true;
    stopping_ = true;
  }
  wake_.notify_all();
  if (housekeeper_.joinable()) housekeeper_.join();
  std::vector<std::shared_ptr<LiveRun>> runs;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, live_run] : runs_) runs.push_back(live_run);
  }
  for (const std::shared_ptr<LiveRun>& live_run : runs) {
    try {
      if (!live_run->finalized) live_run->run->stop();
      finalize(*live_run);
    } catch (const std::exception& error) {
      logger()->error("run {}: shutdown: {}", live_run->id, error.what());
    }
    live_run->run->removeEventListener(live_run->listener);
  }
  flushEvents();
}

}  // namespace evb::server
