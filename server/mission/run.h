// One run of the sorting mission: it owns its world, sensors, tracker, planners and tree, and one
// thread that steps them. Everything outside that thread reads immutable published snapshots and
// posts commands; nothing else touches the world.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/mission/mission_report.h"
#include "server/mission/operator_desk.h"
#include "server/mission/operator_mode.h"
#include "server/mission/tree_debugger.h"
#include "sim/profile.h"
#include "sim/types.h"

namespace evb::server {

using mission::OperatorMode;

/// What a user chooses when creating a run (REST `POST /api/runs` or `evbsort run`).
struct RunConfig {
  std::string scenario = "mini";  // case_a | case_b | mini | a path to a scenario JSON
  std::uint64_t seed = 1;
  OperatorMode operator_mode = OperatorMode::kSim;
  double realtime_factor = 0.0;             // 0 = as fast as possible; 1 = real time (GUI runs)
  double operator_fault_probability = 0.0;  // the simulated person answers wrongly this often
  std::string source_root;                  // repository root (assets/)
  // Groot2 live monitoring of the tree on this port and the next (docs/bt.md); off when unset.
  // Creating the run throws mission::Groot2PortError when a port is taken.
  std::optional<int> groot2_port;
  std::string groot2_host = "127.0.0.1";  // the address the Groot2 publisher binds
  bool profile = false;   // time the trial's parts (sim/profile.h); changes nothing simulated
  std::string tree_file;  // a BT XML to run instead of the scenario's tree (a tree variant)
  // Reload the tree when its file changes (`evbsort run --watch-tree`), as a posted tree is.
  bool watch_tree = false;
  int render_threads = 0;  // threads per camera frame (0: all); see SimulatedTrialOptions
};

enum class RunStatus { kCreated, kRunning, kPaused, kFinished, kStopped, kFailed };
const char* toString(RunStatus status);

// The operator's types are the desk's: one set for the robot, the run and the API.
using mission::OperatorRequest;
using mission::TrackingOutcome;
using sim::ImagePoint;

/// A camera frame as published for the operator page.
struct CameraImage {
  std::uint64_t frame_number = 0;
  double time_s = 0.0;
  std::string rgb_png;
  std::string depth_png;  // 16-bit, mm
  sim::CameraIntrinsics intrinsics;
  Eigen::Isometry3d X_WC_true = Eigen::Isometry3d::Identity();  // ground truth, tests and metrics
};

/// One node of the tree with its live status, for the tree view.
struct TreeNodeView {
  int uid = 0;
  int parent_uid = -1;
  std::string name;
  std::string type;
  std::string status;  // IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED
  std::string path;    // unique in the tree
  double time_running_s = 0.0;
  int failures = 0;
  bool breakpoint = false;
};

using mission::BreakpointHit;
using mission::BreakpointNode;

/// One port of a node, for the tree view's node details.
struct NodePort {
  std::string name;
  std::string direction;  // input | output | inout
  std::string written;    // as written in the XML (or its default): a literal or "{key}"
  std::string key;        // the blackboard key when it is remapped to one
  std::string value;      // its value now, as text ("" when unset)
};

/// A node with its ports and the entries of the blackboard it reads.
struct NodeDetails {
  BreakpointNode node;
  std::string status;
  bool breakpoint = false;
  std::vector<NodePort> ports;
  std::vector<std::pair<std::string, std::string>> blackboard;  // key, value as text (sorted)
};

/// The state published by the run thread after each tree tick (immutable once published).
struct RunSnapshot {
  RunStatus status = RunStatus::kCreated;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double operator_time_s = 0.0;
  double realtime_factor_measured = 0.0;
  int parts_placed = 0;
  int parts_total = 0;
  std::string current_node;  // path of the deepest RUNNING action
  sim::Pose2 base_estimate;
  sim::Pose2 base_truth;
  std::vector<sim::Pose2> global_path;
  std::vector<std::pair<sim::Pose2, double>> elastic_band;  // bubble centre and radius
  std::vector<Eigen::Vector2d> laser_points_W;              // both scans, in the map frame
  struct Obstacle {
    std::string name;
    sim::Pose2 pose;
    std::string shape;                  // "box" | "cylinder"
    double size_x_m = 0, size_y_m = 0;  // box extents or 2 * radius
    double size_z_m = 0;                // height
  };
  std::vector<Obstacle> obstacles;
  struct Part {
    std::string id;
    std::string part_class;
    Eigen::Isometry3d X_WO;
    std::string where;  // tray | held | bin:<class> | floor | ...
  };
  std::vector<Part> parts;
  std::optional<std::string> held_part;
  // The arm for the 3D view: true joint positions by URDF joint name, and the tool frame's path
  // (in B, as planned) over the trajectory it follows and those queued after it.
  std::vector<std::pair<std::string, double>> arm_joints;
  std::vector<Eigen::Vector3d> arm_path_B;
  bool operator_waiting = false;  // a request is open at the operator desk
  std::vector<TreeNodeView> tree;
  int tree_version = 1;
  std::optional<int> tree_version_pending;      // a reload waiting for the next part boundary
  std::optional<BreakpointHit> breakpoint_hit;  // why the run is paused, when a breakpoint did it
  std::optional<std::string> failure;           // why the run failed, when status is kFailed
};

/// An event for the log and the Server-Sent Events stream.
struct RunEvent {
  std::uint64_t sequence = 0;
  double sim_time_s = 0.0;
  std::string type;  // "status" (node status change) | "operator" | "log" | "run"
  std::string json;  // the event's payload as a JSON object
};

/// Errors of run commands that do not fit the run's state (the server answers 409).
struct RunStateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A node name that matches no node of the run's tree (the server answers 404).
struct UnknownNodeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A mission run. Thread-safe: every method may be called from any thread.
class Run {
 public:
  /// Loads the scenario and builds the world; throws on a bad scenario (the message names it).
  Run(std::string id, RunConfig config);
  ~Run();
  Run(const Run&) = delete;
  Run& operator=(const Run&) = delete;

  const std::string& id() const;
  const RunConfig& config() const;

  void start();
  void pause();   // throws RunStateError when not running
  void resume();  // throws RunStateError when not paused
  void stop();    // ends the run; the report covers what was done
  /// Blocks until the run thread has ended (finished, stopped or failed).
  void wait();

  // Debugging the tree. A breakpoint pauses the run when its node starts (leaves IDLE): the tick
  // that started it ends, and the world stops before its next step.
  /// Sets breakpoints on every node `node` names (uid, path, name or type: "Grasp" names the
  /// Grasp of every class subtree); returns them. Throws UnknownNodeError when none.
  std::vector<BreakpointNode> addBreakpoint(const std::string& node);
  /// Removes the breakpoints of the nodes `node` names; returns how many were set. Throws
  /// UnknownNodeError when it names no node.
  int removeBreakpoint(const std::string& node);
  void clearBreakpoints();
  std::vector<BreakpointNode> breakpoints() const;
  /// From paused: runs until the next node starts, then pauses. Throws RunStateError when the
  /// run is not paused.
  void step();
  /// A node's ports and blackboard now. Throws UnknownNodeError for an unknown uid.
  NodeDetails nodeDetails(int uid) const;

  /// Replaces the tree: `xml` (BehaviorTree.CPP v4, its <include>s relative to the run's tree
  /// file) is checked and built now, and throws bt::BtError with the lines of every problem
  /// (the run is untouched). It takes over at the next boundary between parts (a part placed
  /// or given up; at once before the first tick), keeping the root blackboard, whose part
  /// counts become those still to collect. Returns the version it will have.
  int reloadTree(const std::string& xml);
  /// The XML of the tree ticking now, as written (its main file or the text posted).
  std::string treeXml() const;
  /// The trees the run has ticked, oldest first.
  std::vector<TreeVersion> treeVersions() const;

  std::shared_ptr<const RunSnapshot> snapshot() const;
  std::shared_ptr<const CameraImage> camera() const;  // null before the first frame

  std::optional<OperatorRequest> pendingOperatorRequest() const;
  /// The robot's proposed pose (with its overlay) while a request waits for a person to accept
  /// it (assist mode); nothing otherwise.
  std::optional<TrackingOutcome> operatorProposal() const;
  /// PNG bytes of the class picture a request shows (its init points marked); empty if missing.
  std::string operatorPicture(const OperatorRequest& request) const;
  /// Tracks the clicked points on the request's frame. Throws RunStateError when no request is
  /// pending or `frame_number` is not the request's frame; std::invalid_argument for bad points.
  TrackingOutcome submitOperatorPoints(std::uint64_t frame_number,
                                       const std::vector<ImagePoint>& points);
  /// Accepts the last accepted-by-the-gate outcome: the DetectObject node goes on with it.
  void acceptOperatorResult();
  /// Lets the simulated operator answer the pending request.
  void answerOperatorAutomatically();

  /// The report JSON (docs/report.md) for this run (one trial), as far as it has come.
  std::string reportJson() const;
  /// The same as a value (outcome of every part judged from the world's truth now).
  TrialResult trialResult() const;
  /// The scenario's collection order of the classes ("cover_plate_a", ...).
  std::vector<std::string> classOrder() const;
  /// Where the run thread's wall time went (all zero unless config().profile); complete once the
  /// run has ended.
  sim::TrialProfile profile() const;

  using EventListener = std::function<void(const RunEvent&)>;
  /// Listeners are called on the run thread; they must be quick (queue and return).
  int addEventListener(EventListener listener);
  void removeEventListener(int handle);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::server
