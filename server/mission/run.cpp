// The run thread: apply posted commands, step the world by one control tick, let the robot read
// its sensors and command its motors, tick the tree at 10 Hz of simulated time, publish snapshots.
#include "server/mission/run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "bt/error.h"
#include "bt/factory.h"
#include "bt/observer.h"
#include "bt/skills/skills.h"
#include "bt/tree.h"
#include "planning/navigator.h"
#include "server/mission/groot2_publisher.h"
#include "server/mission/mission_report.h"
#include "server/mission/simulated_trial.h"
#include "server/mission/trial_scoring.h"
#include "sim/image_io.h"
#include "sim/scoring.h"
#include "sim/sensors.h"
#include "sim/world.h"

namespace evb::server {

const char* toString(RunStatus status) {
  switch (status) {
    case RunStatus::kCreated:
      return "created";
    case RunStatus::kRunning:
      return "running";
    case RunStatus::kPaused:
      return "paused";
    case RunStatus::kFinished:
      return "finished";
    case RunStatus::kStopped:
      return "stopped";
    case RunStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

namespace {

constexpr double kControlPeriodS = 0.01;  // physics and robot control tick
constexpr int kTicksPerTreeTick = 10;     // the tree ticks at 10 Hz
constexpr double kSnapshotPeriodS = 0.1;

bool isActive(RunStatus status) {
  return status == RunStatus::kCreated || status == RunStatus::kRunning ||
         status == RunStatus::kPaused;
}

std::string toPng(const std::vector<std::uint8_t>& bytes) {
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

struct Run::Impl : bt::StatusObserver {
  Impl(std::string id_in, RunConfig config_in)
      : id(std::move(id_in)), config(std::move(config_in)) {
    mission::SimulatedTrialOptions trial_options;
    trial_options.scenario = config.scenario;
    trial_options.source_root = config.source_root;
    trial_options.seed = config.seed;
    trial_options.person.answers_requests = config.operator_mode == OperatorMode::kSim;
    trial_options.robot.operator_mode = config.operator_mode;
    trial_options.person.fault_probability = config.operator_fault_probability;
    trial_options.render_threads = config.render_threads;
    trial = std::make_unique<mission::SimulatedTrial>(trial_options);
    world = &trial->world();
    robot = &trial->robot();

    const sim::Scenario& scenario = world->scenario();
    skills::registerSkills(*factory, robot);
    // The scenario's tree, or the variant the run was given (either includes the subtrees it
    // uses, as BehaviorTree.CPP files do).
    tree_file = config.tree_file.empty() ? scenario.tree_file : config.tree_file;
    const std::string main_id = factory->registerBehaviorTreeFromFile(tree_file);
    tree_versions.push_back({1, 0.0, config.tree_file.empty() ? "scenario" : "variant"});
    if (config.watch_tree) watched_mtime = fileTime(tree_file);
    tree_xml = readText(tree_file);
    bt::Blackboard::Ptr blackboard = bt::Blackboard::create();
    blackboard->set("n_view_points", bt::Any(static_cast<int>(scenario.view_points.size())));
    for (sim::PartClass part_class : sim::kAllPartClasses) {
      const std::string name(sim::toString(part_class));
      int count = 0;
      for (const sim::PartSpec& part : scenario.parts) count += part.part_class == part_class;
      int attempts = 3;
      for (const sim::CollectionStep& step : scenario.collection_order) {
        if (step.part_class == part_class) attempts = step.n_attempts;
      }
      blackboard->set("n_" + name, bt::Any(count));
      blackboard->set("attempts_" + name, bt::Any(attempts));
    }
    tree = factory->createTree(main_id.empty() ? "SortBattery" : main_id, blackboard);
    if (config.groot2_port) {
      // It only reads statuses the tree reports: a run gives the same results without it.
      groot2 = std::make_unique<mission::Groot2Publisher>(tree, *factory, config.groot2_host,
                                                          *config.groot2_port);
      groot2->setBreakpoints(groot2Breakpoints());
    }
    observeTree();
    publish(RunStatus::kCreated);
  }

  ~Impl() override {
    forgetTree();
    // Its thread calls into this run (Groot2's hooks): it goes before what those calls use.
    groot2.reset();
  }

  // Groot2's breakpoint hooks are the run's breakpoints, set by uid on the run thread.
  mission::Groot2Breakpoints groot2Breakpoints() {
    mission::Groot2Breakpoints hooks;
    hooks.add = [this](std::uint16_t uid) {
      return call([&] {
        const std::vector<BreakpointNode> found =
            mission::TreeDebugger::find(tree, std::to_string(uid));
        std::vector<BreakpointNode> by_uid;
        for (const BreakpointNode& node : found) {
          if (node.uid == uid) by_uid.push_back(node);
        }
        debugger.add(by_uid);
        return !by_uid.empty();
      });
    };
    hooks.remove = [this](std::uint16_t uid) {
      return call([&] { return debugger.remove({BreakpointNode{uid, {}, {}, {}}}) > 0; });
    };
    hooks.clear = [this] {
      const bool held = call([&] {
        debugger.clear();
        return breakpoint_hit.has_value();
      });
      if (held) resumeRun();
    };
    hooks.resume = [this](std::uint16_t uid) {
      if (call([&] { return breakpoint_hit && breakpoint_hit->node.uid == uid; })) resumeRun();
    };
    hooks.list = [this] {
      return call([&] {
        std::vector<std::uint16_t> uids;
        for (const BreakpointNode& node : debugger.breakpoints()) uids.push_back(node.uid);
        return uids;
      });
    };
    return hooks;
  }

  void resumeRun() {
    pause_requested = false;
    commands_cv.notify_all();
  }

  void observeTree() {
    tree_snapshot = std::make_unique<bt::SnapshotObserver>(tree);
    tree.addObserver(tree_snapshot.get());
    tree.addObserver(this);
    tree.addObserver(&debugger);
    if (groot2) tree.addObserver(groot2.get());
  }

  void forgetTree() {
    if (groot2) tree.removeObserver(groot2.get());
    tree.removeObserver(&debugger);
    tree.removeObserver(this);
    if (tree_snapshot) tree.removeObserver(tree_snapshot.get());
  }

  // ------------------------------------------------------------------------ tree reload
  static std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

  static std::optional<std::filesystem::file_time_type> fileTime(const std::string& path) {
    std::error_code error;
    const auto time = std::filesystem::last_write_time(path, error);
    if (error) return std::nullopt;
    return time;
  }

  // Builds the posted tree now, so that every problem is found before it is accepted; it takes
  // over at the next part boundary.
  int prepareTree(const std::string& xml, const std::string& source) {
    auto next = std::make_unique<PendingTree>();
    next->factory = std::make_unique<bt::Factory>();
    skills::registerSkills(*next->factory, robot);
    // Its <include>s resolve against the run's tree file, as that file's own do.
    const std::string name =
        (std::filesystem::path(tree_file).parent_path() / ("(" + source + " tree)")).string();
    next->tree = next->factory->createTreeFromText(xml, tree.rootBlackboard(), name);
    next->source = source;
    next->xml = xml;
    // A newer post replaces a tree still pending, under the same version.
    next->version = tree_versions.back().version + 1;
    const int version = next->version;
    pending_tree = std::move(next);
    emit("tree", {{"version", version}, {"status", "pending"}, {"source", source}});
    if (!tree_started) swapTree();  // a tree not yet ticked is replaced at once
    return version;
  }

  void swapTree() {
    part_boundary = false;
    std::unique_ptr<PendingTree> next = std::move(pending_tree);
    tree.haltTree();  // the old tree's running actions are cancelled
    forgetTree();
    // The new tree starts from its root: each class has the parts the robot has not yet done.
    bt::Blackboard::Ptr blackboard = tree.rootBlackboard();
    for (sim::PartClass part_class : sim::kAllPartClasses) {
      const std::string name(sim::toString(part_class));
      int count = 0;
      for (const sim::PartSpec& part : world->scenario().parts) {
        count += part.part_class == part_class;
      }
      blackboard->set("n_" + name, bt::Any(std::max(0, count - robot->partsDone(part_class))));
    }
    // The old factory outlives the old tree built from it (locals end in reverse order).
    std::unique_ptr<bt::Factory> old_factory = std::move(factory);
    bt::Tree old_tree = std::move(tree);
    tree = std::move(next->tree);
    factory = std::move(next->factory);
    tree.setTime(world->time());
    const std::vector<std::string> dropped = debugger.retarget(tree);
    if (groot2) groot2->setTree(tree, *factory);
    observeTree();
    tree_versions.push_back({next->version, world->time(), next->source});
    tree_xml = std::move(next->xml);
    nlohmann::json payload = {
        {"version", next->version}, {"status", "active"}, {"source", next->source}};
    if (!dropped.empty()) payload["breakpoints_dropped"] = dropped;
    emit("tree", payload);
    spdlog::info("run {}: tree version {} ({}) takes over at {:.1f} s", id, next->version,
                 next->source, world->time());
  }

  // `evbsort run --watch-tree`: the tree file changed; a broken edit is reported and ignored.
  void reloadWatchedFile() {
    const auto now = std::chrono::steady_clock::now();
    if (now < next_watch_check) return;
    next_watch_check = now + std::chrono::milliseconds(500);
    const auto time = fileTime(tree_file);
    if (!time || time == watched_mtime) return;
    watched_mtime = time;
    try {
      // The same guard as the factory's reads: an edit may leave something else at the path.
      std::error_code error;
      if (!std::filesystem::is_regular_file(tree_file, error) ||
          std::filesystem::file_size(tree_file, error) > bt::Factory::kMaxFileBytes) {
        throw bt::BtError(tree_file + ": not a regular file of at most " +
                          std::to_string(bt::Factory::kMaxFileBytes) + " bytes");
      }
      prepareTree(readText(tree_file), "watched file");
      spdlog::info("run {}: {} changed: it takes over at the next part", id, tree_file);
    } catch (const std::exception& error) {
      spdlog::error("run {}: {} changed but does not load; the run keeps its tree:\n{}", id,
                    tree_file, error.what());
      emit("tree", {{"status", "rejected"}, {"source", "watched file"}, {"error", error.what()}});
    }
  }

  // ------------------------------------------------------------------------ events
  void onStatusChange(const bt::StatusChange& change) override {
    // Collection time per class: while its subtree node runs.
    const std::string& id_of = change.node->registrationId();
    if (id_of == "SubTree") {
      const std::string& name = change.node->name();
      if (change.status == bt::NodeStatus::kRunning) {
        class_started_s[name] = world->time();
      } else if (change.previous == bt::NodeStatus::kRunning) {
        class_time_s[name] += world->time() - class_started_s[name];
      }
    }
    // A part placed or given up ends a cycle: a pending tree may take over.
    if (pending_tree && change.status == bt::NodeStatus::kSuccess &&
        (id_of == "Place" || id_of == "GiveUpPart")) {
      part_boundary = true;
    }
    nlohmann::json payload = {{"uid", change.uid},
                              {"path", std::string(change.path)},
                              {"id", id_of},
                              {"prev", std::string(bt::toString(change.previous))},
                              {"status", std::string(bt::toString(change.status))}};
    emit("status", payload);
  }

  void emit(const std::string& type, const nlohmann::json& payload) {
    RunEvent event;
    event.sequence = ++event_sequence;
    event.sim_time_s = world->time();
    event.type = type;
    // Names from tree files reach the events: invalid UTF-8 in an asset must not throw here.
    event.json = payload.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    std::vector<EventListener> current;
    {
      std::lock_guard lock(listeners_mutex);
      for (const auto& [handle, listener] : listeners) current.push_back(listener);
    }
    for (const EventListener& listener : current) listener(event);
  }

  // ---------------------------------------------------------------------- the thread
  template <typename F>
  auto call(F function) -> decltype(function()) {
    using R = decltype(function());
    auto task = std::make_shared<std::packaged_task<R()>>(std::move(function));
    std::future<R> result = task->get_future();
    bool queued = false;
    {
      std::lock_guard lock(commands_mutex);
      if (thread_alive.load()) {
        commands.push_back([task] { (*task)(); });
        queued = true;
      }
    }
    if (queued) {
      commands_cv.notify_all();
    } else {
      // No run thread (not started, or its loop has ended): run here once nothing else holds
      // the world.
      std::lock_guard lock(world_mutex);
      (*task)();
    }
    return result.get();
  }

  void runCommands() {
    std::deque<std::function<void()>> pending;
    {
      std::lock_guard lock(commands_mutex);
      pending.swap(commands);
    }
    for (auto& command : pending) command();
  }

  void loop() {
    std::lock_guard world_lock(world_mutex);
    const sim::ProfileRecording recording(config.profile ? &profile : nullptr);
    const auto wall_start = std::chrono::steady_clock::now();
    const double sim_start = world->time();
    status = RunStatus::kRunning;
    emit("run", {{"status", "running"}});
    int tick = 0;
    double next_snapshot_s = 0.0;
    std::uint64_t last_request = 0;
    bool desk_open = false;
    while (true) {
      runCommands();
      if (stop_requested) {
        status = RunStatus::kStopped;
        break;
      }
      if (pause_requested) {
        if (status != RunStatus::kPaused) {
          status = RunStatus::kPaused;
          publish(status);
          emit("run", {{"status", "paused"}});
        }
        std::unique_lock lock(commands_mutex);
        commands_cv.wait_for(lock, std::chrono::milliseconds(50));
        continue;
      }
      if (status == RunStatus::kPaused) {
        breakpoint_hit.reset();
        status = RunStatus::kRunning;
        emit("run", {{"status", "running"}});
      }
      try {
        trial->step(kControlPeriodS);
        if (++tick % kTicksPerTreeTick == 0) {
          tree.setTime(world->time());
          const sim::ProfileScope timed(sim::ProfileSection::kTree);
          const bt::NodeStatus root = tree.tickExactlyOnce();
          tree_started = true;
          if (bt::isCompleted(root)) {
            status = RunStatus::kFinished;
            break;
          }
          if (part_boundary && pending_tree) swapTree();
          if (std::optional<BreakpointHit> hit = debugger.takeHit()) {
            breakpoint_hit = hit;
            pause_requested = true;
            if (groot2) groot2->breakpointReached(hit->node.uid);
            emit("breakpoint", {{"uid", hit->node.uid},
                                {"path", hit->node.path},
                                {"name", hit->node.name},
                                {"type", hit->node.type},
                                {"step", hit->by_step}});
          }
          if (config.watch_tree) reloadWatchedFile();
        }
      } catch (const std::exception& error) {
        failure = error.what();
        status = RunStatus::kFailed;
        spdlog::error("run {}: {}", id, error.what());
        break;
      }
      if (auto request = robot->desk().request(); request && request->request_id != last_request) {
        last_request = request->request_id;
        publish(status);  // the request's frame is on camera.png before anyone hears of it
        emit("operator", {{"request_id", request->request_id},
                          {"frame", request->frame_number},
                          {"class", std::string(sim::toString(request->part_class))},
                          {"rejection", request->last_rejection.value_or("")}});
      }
      // The end of the operator's wait (accepted, answered or cancelled), for the run's timeline.
      const bool open = robot->desk().isOpen();
      if (desk_open && !open) emit("operator", {{"request_id", last_request}, {"closed", true}});
      desk_open = open;
      if (world->time() >= next_snapshot_s) {
        next_snapshot_s = world->time() + kSnapshotPeriodS;
        wall_time_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
        publish(status);
      }
      if (world->time() - sim_start > max_sim_time_s) {
        failure = "the run exceeded its sim-time limit of " + std::to_string(max_sim_time_s) + " s";
        status = RunStatus::kFailed;
        break;
      }
      pace(wall_start, sim_start);
    }
    wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    tree.haltTree();
    publish(status);
    emit("run", {{"status", toString(status)}});
    // A command posted while the loop was ending must still be answered, or its caller waits
    // for ever: stop taking posts, then run what came in.
    {
      std::lock_guard lock(commands_mutex);
      thread_alive = false;
    }
    runCommands();
  }

  // A GUI run keeps to its real-time factor; a person answering the operator request always
  // takes real time, so a web-operator request is waited for at real time at least.
  void pace(std::chrono::steady_clock::time_point wall_start, double sim_start) {
    double factor = config.realtime_factor;
    const bool waiting_for_person = (config.operator_mode == OperatorMode::kWeb ||
                                     config.operator_mode == OperatorMode::kAssist) &&
                                    robot->desk().isOpen();
    if (waiting_for_person && (factor <= 0.0 || factor > 1.0)) factor = 1.0;
    if (factor <= 0.0) {
      paced_reference.reset();
      return;
    }
    if (!paced_reference || paced_factor != factor) {
      paced_reference = {std::chrono::steady_clock::now(), world->time()};
      paced_factor = factor;
    }
    const double sim_elapsed = world->time() - paced_reference->second;
    const auto due =
        paced_reference->first + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(sim_elapsed / factor));
    std::unique_lock lock(commands_mutex);
    commands_cv.wait_until(lock, due,
                           [this] { return !commands.empty() || stop_requested.load(); });
    (void)wall_start;
    (void)sim_start;
  }

  // ------------------------------------------------------------------------ snapshots
  void publish(RunStatus current) {
    const sim::ProfileScope timed(sim::ProfileSection::kSnapshots);
    auto snap = std::make_shared<RunSnapshot>();
    snap->status = current;
    snap->sim_time_s = world->time();
    snap->wall_time_s = wall_time_s;
    snap->operator_time_s = robot->desk().operatorTimeS();
    snap->realtime_factor_measured = wall_time_s > 0 ? world->time() / wall_time_s : 0.0;
    snap->base_estimate = robot->estimatedBasePose();
    snap->base_truth = world->trueBasePose();
    const planning::Navigator& nav = robot->navigation().navigator();
    snap->global_path = nav.globalPath();
    for (const auto& bubble : nav.band().bubbles()) {
      snap->elastic_band.push_back({{bubble.b.x(), bubble.b.y(), bubble.yaw}, bubble.radius_m});
    }
    for (const sim::LaserScan& scan : robot->navigation().lastScans()) {
      for (std::size_t i = 0; i < scan.ranges_m.size(); i += 2) {
        const float r = scan.ranges_m[i];
        if (!(r >= scan.range_min_m && r <= scan.range_max_m)) continue;
        const double angle = scan.angle_min_rad + i * scan.angle_increment_rad;
        const Eigen::Vector3d p_W =
            scan.X_WL_true * Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), 0.0);
        snap->laser_points_W.emplace_back(p_W.x(), p_W.y());
      }
    }
    for (const sim::ObstacleState& obstacle : world->obstacles()) {
      RunSnapshot::Obstacle o;
      o.name = obstacle.name;
      o.pose = obstacle.spec.pose;
      o.shape = obstacle.spec.shape.kind == sim::ObstacleShapeSpec::Kind::kBox ? "box" : "cylinder";
      o.size_x_m = obstacle.spec.shape.size_m.x();
      o.size_y_m = obstacle.spec.shape.size_m.y();
      o.size_z_m = obstacle.spec.shape.size_m.z();
      snap->obstacles.push_back(o);
    }
    const std::vector<sim::PartState> parts = world->partStates();
    const std::vector<sim::PartScore> scores =
        sim::scoreParts(world->scenario(), world->catalog(), parts);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      RunSnapshot::Part p;
      p.id = parts[i].id;
      p.part_class = std::string(sim::toString(parts[i].part_class));
      p.X_WO = parts[i].X_WO;
      const sim::PartScore& score = scores[i];
      p.where = score.bin_id.empty()
                    ? sim::toString(score.location)
                    : std::string(sim::toString(score.location)) + ":" + score.bin_id;
      snap->parts_placed += score.location == sim::PartLocation::kInOwnBin;
      snap->parts.push_back(std::move(p));
    }
    snap->parts_total = static_cast<int>(parts.size());
    if (auto held = world->heldPartId()) snap->held_part = *held;
    publishArm(*snap);
    snap->operator_waiting = robot->desk().isOpen();
    const bt::TreeSnapshot tree_view = tree_snapshot->snapshot();
    std::string deepest;
    int deepest_depth = -1;
    for (const bt::NodeSnapshot& node : tree_view.nodes) {
      TreeNodeView view;
      view.uid = node.uid;
      view.parent_uid = node.parent_uid == 0 ? -1 : node.parent_uid;
      view.name = node.name;
      view.type = node.id;
      view.status = std::string(bt::toString(node.status));
      view.path = node.path;
      view.time_running_s = node.running_time_s;
      view.failures = static_cast<int>(node.failure_count);
      view.breakpoint = debugger.has(node.uid);
      if (node.status == bt::NodeStatus::kRunning && node.depth > deepest_depth) {
        deepest_depth = node.depth;
        deepest = node.path;
      }
      snap->tree.push_back(std::move(view));
    }
    snap->current_node = deepest;
    snap->tree_version = tree_versions.back().version;
    if (pending_tree) snap->tree_version_pending = pending_tree->version;
    snap->breakpoint_hit = breakpoint_hit;
    if (!failure.empty()) snap->failure = failure;
    // A newer camera frame (rendered for an operator request) becomes the published image.
    if (const sim::RgbdFrame* frame = robot->detectionDriver().lastFrame();
        frame != nullptr && frame->frame_number != published_frame) {
      auto image = std::make_shared<CameraImage>();
      image->frame_number = frame->frame_number;
      image->time_s = frame->time_s;
      image->rgb_png = toPng(sim::encodeRgbPng(*frame));
      image->depth_png = toPng(sim::encodeDepthPng(*frame));
      image->intrinsics = frame->intrinsics;
      image->X_WC_true = frame->X_WC_true;
      published_frame = frame->frame_number;
      std::lock_guard lock(snapshot_mutex);
      camera_image = std::move(image);
    }
    std::lock_guard lock(snapshot_mutex);
    snapshot = std::move(snap);
  }

  // The arm's joints and its planned tool path, for the 3D view. A trajectory is sampled at
  // kPathSamples instants (its waypoints may be dense), once: a plan lives for many snapshots.
  void publishArm(RunSnapshot& snap) {
    const sim::RobotModel& model = world->robot();
    const std::vector<std::string>& names = model.armJoints();
    const std::vector<double> q = world->armJointPositions();
    for (std::size_t i = 0; i < names.size() && i < q.size(); ++i) {
      snap.arm_joints.emplace_back(names[i], q[i]);
    }
    std::vector<PlannedPath> paths;
    for (const sim::JointTrajectory* trajectory : robot->armExecutor().plannedTrajectories()) {
      if (trajectory->empty()) continue;
      const auto same = [&](const PlannedPath& known) {
        return known.trajectory == trajectory && known.points == trajectory->times_s.size() &&
               known.duration_s == trajectory->duration_s() &&
               known.start == trajectory->positions_rad.front();
      };
      auto known = std::find_if(planned_paths.begin(), planned_paths.end(), same);
      paths.push_back(known != planned_paths.end() ? std::move(*known)
                                                   : samplePath(model, *trajectory));
      snap.arm_path_B.insert(snap.arm_path_B.end(), paths.back().path_B.begin(),
                             paths.back().path_B.end());
    }
    planned_paths = std::move(paths);
  }

  struct PlannedPath {
    const sim::JointTrajectory* trajectory = nullptr;  // identifies it with the three below
    std::size_t points = 0;
    double duration_s = 0.0;
    sim::ArmConfig start = sim::ArmConfig::Zero();
    std::vector<Eigen::Vector3d> path_B;
  };

  static PlannedPath samplePath(const sim::RobotModel& model,
                                const sim::JointTrajectory& trajectory) {
    constexpr int kPathSamples = 48;
    PlannedPath planned{&trajectory,
                        trajectory.times_s.size(),
                        trajectory.duration_s(),
                        trajectory.positions_rad.front(),
                        {}};
    const bool timed = trajectory.velocities_radps.size() == trajectory.times_s.size();
    const int samples =
        timed ? kPathSamples : static_cast<int>(trajectory.positions_rad.size()) - 1;
    for (int k = 0; k <= samples; ++k) {
      const sim::ArmConfig q_k = timed
                                     ? trajectory.positionAt(trajectory.duration_s() * k / samples)
                                     : trajectory.positions_rad[k];
      const std::vector<double> q_rad(q_k.data(), q_k.data() + q_k.size());
      planned.path_B.push_back(
          model.framePoseInBase(model.gripper().tool_frame, q_rad).translation());
    }
    return planned;
  }

  // The class picture for the operator page, read once per class.
  std::string classPicture(const std::string& path) {
    auto cached = pictures.find(path);
    if (cached != pictures.end()) return cached->second;
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && bytes.empty()) spdlog::warn("run {}: class picture {} is missing", id, path);
    return pictures[path] = bytes;
  }

  TrialResult trialResult() const {
    TrialResult result = scoreTrial(*trial, config.seed, wall_time_s, class_time_s);
    if (tree_versions.size() > 1) {
      result.tree_versions = tree_versions;
      // The version that released a part is the one ticking at its release.
      const auto& logs = trial->ledger().logs();
      for (PartResult& part : result.parts) {
        const auto log = logs.find(part.id);
        if (log == logs.end() || log->second.release_time_s < 0) continue;
        for (const TreeVersion& version : tree_versions) {
          if (version.from_sim_time_s <= log->second.release_time_s) {
            part.tree_version = version.version;
          }
        }
      }
    }
    return result;
  }

  std::string id;
  RunConfig config;
  std::unique_ptr<mission::SimulatedTrial> trial;
  sim::World* world = nullptr;         // the trial's
  mission::KmrRobot* robot = nullptr;  // the trial's
  // The tree and the factory that built it (its nodes use the factory's registrations).
  std::unique_ptr<bt::Factory> factory = std::make_unique<bt::Factory>();
  bt::Tree tree;
  std::string tree_file;  // the run's tree file: reloads resolve <include>s against it
  std::string tree_xml;   // the text of the tree ticking (its main file; <include>s as written)
  std::unique_ptr<bt::SnapshotObserver> tree_snapshot;
  mission::TreeDebugger debugger;
  std::optional<BreakpointHit> breakpoint_hit;  // the run thread's; published in snapshots
  struct PendingTree {
    std::unique_ptr<bt::Factory> factory;
    bt::Tree tree;
    std::string source;
    std::string xml;
    int version = 0;
  };
  std::unique_ptr<PendingTree> pending_tree;  // a reload waiting for the next part boundary
  bool part_boundary = false;
  bool tree_started = false;  // ticked at least once
  std::vector<TreeVersion> tree_versions;
  std::optional<std::filesystem::file_time_type> watched_mtime;
  std::chrono::steady_clock::time_point next_watch_check;
  std::unique_ptr<mission::Groot2Publisher> groot2;  // when config.groot2_port is set
  std::map<std::string, double> class_started_s;
  std::map<std::string, double> class_time_s;
  std::map<std::string, std::string> pictures;
  std::vector<PlannedPath> planned_paths;  // the tool paths of the arm's plan, as last published

  std::mutex world_mutex;     // held by the run thread while it lives
  sim::TrialProfile profile;  // the run thread's, when config.profile
  std::thread thread;
  std::atomic<bool> thread_alive{false};
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> pause_requested{false};
  std::atomic<RunStatus> status{RunStatus::kCreated};
  std::string failure;
  double wall_time_s = 0.0;
  double max_sim_time_s = 4.0 * 3600.0;
  std::optional<std::pair<std::chrono::steady_clock::time_point, double>> paced_reference;
  double paced_factor = 0.0;

  std::mutex commands_mutex;
  std::condition_variable commands_cv;
  std::deque<std::function<void()>> commands;

  mutable std::mutex snapshot_mutex;
  std::shared_ptr<const RunSnapshot> snapshot;
  std::shared_ptr<const CameraImage> camera_image;
  std::uint64_t published_frame = 0;

  std::mutex listeners_mutex;
  std::map<int, EventListener> listeners;
  int next_listener = 1;
  std::atomic<std::uint64_t> event_sequence{0};
};

Run::Run(std::string id, RunConfig config)
    : impl_(std::make_unique<Impl>(std::move(id), std::move(config))) {}

Run::~Run() {
  stop();
  wait();
}

const std::string& Run::id() const { return impl_->id; }
const RunConfig& Run::config() const { return impl_->config; }

void Run::start() {
  if (impl_->status != RunStatus::kCreated || impl_->thread.joinable()) {
    throw RunStateError("run " + impl_->id + " was already started");
  }
  impl_->thread_alive = true;
  impl_->thread = std::thread([impl = impl_.get()] { impl->loop(); });
}

void Run::pause() {
  if (impl_->status != RunStatus::kRunning) {
    throw RunStateError(std::string("run ") + impl_->id + " is " + toString(impl_->status) +
                        ", not running");
  }
  impl_->pause_requested = true;
  impl_->commands_cv.notify_all();
}

void Run::resume() {
  if (impl_->status != RunStatus::kPaused && !impl_->pause_requested) {
    throw RunStateError(std::string("run ") + impl_->id + " is " + toString(impl_->status) +
                        ", not paused");
  }
  impl_->pause_requested = false;
  impl_->commands_cv.notify_all();
}

void Run::stop() {
  impl_->stop_requested = true;
  impl_->commands_cv.notify_all();
}

void Run::wait() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

namespace {

const char* directionName(bt::PortDirection direction) {
  switch (direction) {
    case bt::PortDirection::kInput:
      return "input";
    case bt::PortDirection::kOutput:
      return "output";
    case bt::PortDirection::kInOut:
      return "inout";
  }
  return "input";
}

}  // namespace

std::vector<BreakpointNode> Run::addBreakpoint(const std::string& node) {
  return impl_->call([&] {
    std::vector<BreakpointNode> found = mission::TreeDebugger::find(impl_->tree, node);
    if (found.empty()) {
      throw UnknownNodeError("run " + impl_->id + ": no node of its tree is named '" + node +
                             "' (a uid, path, name or type)");
    }
    impl_->debugger.add(found);
    return found;
  });
}

int Run::removeBreakpoint(const std::string& node) {
  return impl_->call([&] {
    const std::vector<BreakpointNode> found = mission::TreeDebugger::find(impl_->tree, node);
    if (found.empty()) {
      throw UnknownNodeError("run " + impl_->id + ": no node of its tree is named '" + node + "'");
    }
    return impl_->debugger.remove(found);
  });
}

void Run::clearBreakpoints() {
  impl_->call([&] { impl_->debugger.clear(); });
}

std::vector<BreakpointNode> Run::breakpoints() const {
  return impl_->call([impl = impl_.get()] { return impl->debugger.breakpoints(); });
}

void Run::step() {
  impl_->call([&] {
    if (impl_->status != RunStatus::kPaused) {
      throw RunStateError(std::string("run ") + impl_->id + " is " + toString(impl_->status) +
                          ", not paused: only a paused run steps");
    }
    impl_->debugger.stepToNextNode();
  });
  resume();
}

NodeDetails Run::nodeDetails(int uid) const {
  return impl_->call([&] {
    const bt::TreeNode* node =
        uid > 0 && uid <= 0xffff ? impl_->tree.nodeByUid(static_cast<std::uint16_t>(uid)) : nullptr;
    if (node == nullptr) {
      throw UnknownNodeError("run " + impl_->id + ": its tree has no node " + std::to_string(uid));
    }
    NodeDetails details;
    details.node = {node->uid(), node->fullPath(), node->name(), node->registrationId()};
    details.status = std::string(bt::toString(node->status()));
    details.breakpoint = impl_->debugger.has(node->uid());
    for (const bt::PortBinding& port : node->config().ports) {
      NodePort out;
      out.name = port.info.name;
      out.direction = directionName(port.info.direction);
      out.written = port.raw;
      out.key = port.key;
      if (port.entry != nullptr) {
        out.value = port.entry->value.empty() ? "" : port.entry->value.toString();
      } else if (!port.literal.empty()) {
        out.value = port.literal.toString();
      }
      details.ports.push_back(std::move(out));
    }
    if (const bt::Blackboard::Ptr& blackboard = node->config().blackboard) {
      for (const std::string& key : blackboard->keys()) {
        const bt::Blackboard::Entry* entry = blackboard->getEntry(key);
        details.blackboard.emplace_back(
            key, entry == nullptr || entry->value.empty() ? "" : entry->value.toString());
      }
    }
    return details;
  });
}

int Run::reloadTree(const std::string& xml) {
  return impl_->call([&] {
    if (!isActive(impl_->status)) {
      throw RunStateError(std::string("run ") + impl_->id + " has ended (" +
                          toString(impl_->status) + "): its tree can no longer change");
    }
    return impl_->prepareTree(xml, "posted");
  });
}

std::string Run::treeXml() const {
  return impl_->call([impl = impl_.get()] { return impl->tree_xml; });
}

std::vector<TreeVersion> Run::treeVersions() const {
  return impl_->call([impl = impl_.get()] { return impl->tree_versions; });
}

std::shared_ptr<const RunSnapshot> Run::snapshot() const {
  std::lock_guard lock(impl_->snapshot_mutex);
  return impl_->snapshot;
}

std::shared_ptr<const CameraImage> Run::camera() const {
  std::lock_guard lock(impl_->snapshot_mutex);
  return impl_->camera_image;
}

std::optional<OperatorRequest> Run::pendingOperatorRequest() const {
  return impl_->call([impl = impl_.get()] { return impl->robot->desk().request(); });
}

std::optional<TrackingOutcome> Run::operatorProposal() const {
  return impl_->call([impl = impl_.get()]() -> std::optional<TrackingOutcome> {
    const mission::OperatorDesk& desk = impl->robot->desk();
    const std::optional<OperatorRequest> request = desk.request();
    if (!request || !request->proposed || !desk.awaitingAcceptance()) return std::nullopt;
    return desk.lastOutcome();
  });
}

std::string Run::operatorPicture(const OperatorRequest& request) const {
  return impl_->call([&] { return impl_->classPicture(request.picture_path); });
}

namespace {

// The desk's state errors are the run's: the server answers them with 409.
template <typename F>
auto asRunStateError(F function) -> decltype(function()) {
  try {
    return function();
  } catch (const mission::OperatorStateError& error) {
    throw RunStateError(error.what());
  }
}

}  // namespace

TrackingOutcome Run::submitOperatorPoints(std::uint64_t frame_number,
                                          const std::vector<ImagePoint>& points) {
  return impl_->call([&] {
    return asRunStateError([&] { return impl_->robot->desk().submit(frame_number, points); });
  });
}

void Run::acceptOperatorResult() {
  impl_->call([&] { asRunStateError([&] { impl_->robot->desk().accept(); }); });
}

void Run::answerOperatorAutomatically() {
  impl_->call([&] { asRunStateError([&] { impl_->trial->person().answerNow(); }); });
}

TrialResult Run::trialResult() const {
  return impl_->call([impl = impl_.get()] { return impl->trialResult(); });
}

sim::TrialProfile Run::profile() const {
  std::lock_guard lock(impl_->world_mutex);  // the run thread holds it while it records
  return impl_->profile;
}

std::vector<std::string> Run::classOrder() const {
  std::vector<std::string> order;
  for (const sim::CollectionStep& step : impl_->world->scenario().collection_order) {
    order.emplace_back(sim::toString(step.part_class));
  }
  return order;
}

std::string Run::reportJson() const {
  MissionReport report;
  report.scenario = impl_->world->scenario().name;
  report.operator_mode = std::string(toString(impl_->config.operator_mode));
  report.class_order = classOrder();
  report.trials.push_back(trialResult());
  return toJson(report);
}

int Run::addEventListener(EventListener listener) {
  std::lock_guard lock(impl_->listeners_mutex);
  const int handle = impl_->next_listener++;
  impl_->listeners[handle] = std::move(listener);
  return handle;
}

void Run::removeEventListener(int handle) {
  std::lock_guard lock(impl_->listeners_mutex);
  impl_->listeners.erase(handle);
}

}  // namespace evb::server
