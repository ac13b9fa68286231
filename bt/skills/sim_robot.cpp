// SimRobot: the simulated robot's driver. Long actions are small state machines advanced by
// update() on the run thread; nothing here blocks on wall-clock time.
#include "bt/skills/sim_robot.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <set>
#include <stdexcept>

#include "perception/object_model.h"
#include "perception/simulated_operator.h"
#include "perception/tracker.h"
#include "perception/tray_map.h"
#include "planning/arm_planner.h"
#include "planning/collision_model.h"
#include "planning/grasp_planner.h"
#include "planning/kinematics.h"
#include "planning/navigator.h"
#include "planning/occupancy_map.h"
#include "planning/part_geometry.h"
#include "planning/place_planner.h"
#include "planning/trajectory_timing.h"
#include "sim/image_io.h"
#include "sim/obstacle_scheduler.h"
#include "sim/occupancy_map_builder.h"
#include "sim/scoring.h"
#include "sim/sensors.h"
#include "sim/world.h"

namespace evb::skills {
namespace {

std::shared_ptr<spdlog::logger> logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto existing = spdlog::get("robot");
    return existing ? existing : spdlog::default_logger()->clone("robot");
  }();
  return instance;
}

planning::ArmConfig toArmConfig(const std::vector<double>& q) {
  planning::ArmConfig config = planning::ArmConfig::Zero();
  for (int i = 0; i < planning::kArmDof && i < static_cast<int>(q.size()); ++i) config[i] = q[i];
  return config;
}

// One step of an arm activity: a trajectory to follow, a vacuum command, a wait, or a check or
// plan made when the step is reached (it may append steps and fails with a reason).
struct ArmStep {
  enum class Kind { kTrajectory, kVacuum, kWait, kCall };
  Kind kind = Kind::kWait;
  sim::JointTrajectory trajectory;
  bool vacuum_on = false;
  double wait_s = 0.0;
  std::function<std::optional<std::string>()> call;  // returns a failure reason
};

}  // namespace

struct SimRobot::Impl {
  Impl(sim::World& world_in, sim::Sensors& sensors_in, SimRobotOptions options_in)
      : world(world_in),
        sensors(sensors_in),
        options(std::move(options_in)),
        scenario(world.scenario()),
        kinematics(planning::Kinematics::fromSourceRoot(options.source_root)),
        collision(kinematics),
        planner(collision),
        timing(kinematics.limits()),
        part_geometries(planning::loadPartGeometries(world_in.scenario().catalog_file)),
        grasp_planner(collision, graspOptions(options_in)),
        place_planner(collision, graspOptions(options_in)),
        tracker(perception::defaultModelsDir(options.source_root)),
        simulated_operator(options.seed * 7919 + 17, operatorConfig(options)),
        navigator(buildMap(world_in, world_in.scenario()), navigatorConfig(options)),
        obstacle_scheduler(world_in.scenario().obstacle_policy, options.seed * 104729 + 3),
        tray_map(trayFloor(world_in.scenario().tray)) {
    navigator.initializePose(scenario.start_pose);
    for (const sim::PartClass part_class : sim::kAllPartClasses) {
      all_models.push_back(&tracker.model(part_class));
    }
  }

  static perception::TrayFloor trayFloor(const sim::TraySpec& tray) {
    return {tray.center_m, 2.0 * tray.innerHalfSize(), tray.floor_top_z_m};
  }

  static planning::GraspOptions graspOptions(const SimRobotOptions& options) {
    planning::GraspOptions grasp;
    grasp.time_limit_s = options.arm_plan_time_limit_s;
    grasp.seed = options.seed * 7 + 5;
    return grasp;
  }

  static perception::OperatorConfig operatorConfig(const SimRobotOptions& options) {
    perception::OperatorConfig config;
    config.pixel_sigma = options.operator_pixel_sigma_px;
    config.reaction_time_s = options.operator_reaction_time_s;
    config.fault_probability = options.operator_fault_probability;
    return config;
  }

  static planning::NavigatorConfig navigatorConfig(const SimRobotOptions& options) {
    planning::NavigatorConfig config;
    config.robot =
        planning::loadNavRobotParams(options.source_root + "/assets/robot/kmr_iiwa.json");
    config.amcl.seed = options.seed * 104729 + 3;
    return config;
  }

  // The map the robot navigates on: the static scene at laser height, as a survey would give.
  static std::shared_ptr<const planning::OccupancyMap> buildMap(sim::World& world,
                                                                const sim::Scenario& scenario) {
    sim::OccupancyMapOptions map_options;
    map_options.reachable_from = Eigen::Vector2d(scenario.start_pose.x, scenario.start_pose.y);
    const sim::OccupancyGrid grid =
        sim::OccupancyMapBuilder(map_options).build(world.sceneGeometry());
    return std::make_shared<const planning::OccupancyMap>(grid);
  }

  double now() const { return world.time(); }
  planning::ArmConfig armConfig() const { return toArmConfig(world.armJointPositions()); }

  Eigen::Isometry3d estimatedCameraPose() const {
    return planning::toIsometry(navigator.estimate()) * kinematics.cameraPose(armConfig());
  }

  std::uint64_t nextPlanSeed() { return options.seed * 1000003 + (++plan_counter); }

  // ------------------------------------------------------------------------- sensors and motion
  void update(double dt_s) {
    const double t = now();
    if (t + 1e-9 >= next_laser_time_s) {
      sensors.sync(world.sceneGeometry());
      scans = sensors.scanLasers(planning::toIsometry(world.trueBasePose()), t);
      next_laser_time_s = t + options.laser_period_s;
    }
    const planning::NavUpdate nav = navigator.update(world.odometry(), scans, t);
    if (navigating && drive_unannounced && !navigator.globalPath().empty()) announceDrive();
    world.setBaseVelocity(nav.cmd_vel.vx, nav.cmd_vel.vy, nav.cmd_vel.wz);
    if (navigating && now() - nav_started_s > options.navigation_timeout_s) {
      const sim::Pose2 here = navigator.estimate();
      const sim::Pose2 goal = navigator.goal();
      logger()->warn(
          "t={:.1f}s: navigation timed out at ({:.3f}, {:.3f}, {:.3f}), goal ({:.3f}, "
          "{:.3f}, {:.3f})",
          now(), here.x, here.y, here.yaw, goal.x, goal.y, goal.yaw);
      navigator.cancel();
      navigating = false;
      nav_progress = Progress::failed("navigation_timeout");
    }
    if (navigating) {
      if (nav.status == planning::NavStatus::kSucceeded) {
        navigating = false;
        nav_progress = Progress::succeeded();
        if (logger()->should_log(spdlog::level::debug)) {
          // The true pose is for the log only: how far from the goal the base really stopped.
          const sim::Pose2 goal = navigator.goal(), here = navigator.estimate(),
                           truth = world.trueBasePose();
          logger()->debug(
              "t={:.1f}s: arrived, estimate off the goal by {:.3f} m / {:.2f} deg, truth by "
              "{:.3f} m / {:.2f} deg",
              now(), std::hypot(here.x - goal.x, here.y - goal.y),
              std::abs(planning::wrapAngle(here.yaw - goal.yaw)) * 180.0 / M_PI,
              std::hypot(truth.x - goal.x, truth.y - goal.y),
              std::abs(planning::wrapAngle(truth.yaw - goal.yaw)) * 180.0 / M_PI);
        }
      } else if (nav.status == planning::NavStatus::kFailed) {
        navigating = false;
        nav_progress = Progress::failed(nav.reason.empty() ? "navigation failed" : nav.reason);
      }
    }
    updateArm();
    watchHeldPart();
    updateDetection();
    (void)dt_s;
  }

  // Case B: the environment answers the start of a drive to a bin or across the table with an
  // obstacle on the planned path (the scenario's seeded policy); the robot sees it only through
  // its lasers.
  void announceDrive() {
    drive_unannounced = false;
    const sim::Pose2 goal = navigator.goal(), here = navigator.estimate();
    sim::DriveKind kind = sim::DriveKind::kOther;
    for (const sim::BinSpec& bin : scenario.bins) {
      const auto place = scenario.basePose(bin.place_pose_id);
      if (place && std::hypot(place->x - goal.x, place->y - goal.y) < 0.05) {
        kind = sim::DriveKind::kToBin;
      }
    }
    if (kind == sim::DriveKind::kOther && (goal.y > 0.0) != (here.y > 0.0)) {
      kind = sim::DriveKind::kToOtherSide;
    }
    std::vector<Eigen::Vector2d> path;
    for (const sim::Pose2& p : navigator.globalPath()) path.emplace_back(p.x, p.y);
    if (const auto obstacle = obstacle_scheduler.onDriveStart(kind, path)) {
      const int id = world.spawnObstacle(*obstacle);
      logger()->debug("t={:.1f}s: obstacle {} appears at ({:.2f}, {:.2f}) on the way", now(), id,
                      obstacle->pose.x, obstacle->pose.y);
    }
  }

  void updateArm() {
    while (arm_progress.isRunning()) {
      if (arm_steps.empty()) {
        arm_progress = Progress::succeeded();
        return;
      }
      ArmStep& step = arm_steps.front();
      switch (step.kind) {
        case ArmStep::Kind::kTrajectory:
          if (!step_started) {
            world.setArmTrajectory(step.trajectory);
            step_started = true;
            logger()->debug("t={:.2f}s: arm trajectory of {:.2f} s ({} points)", now(),
                            step.trajectory.times_s.empty() ? 0.0 : step.trajectory.times_s.back(),
                            step.trajectory.times_s.size());
            return;
          }
          if (!world.armTrajectoryDone()) return;
          break;
        case ArmStep::Kind::kVacuum:
          world.setVacuum(step.vacuum_on);
          break;
        case ArmStep::Kind::kWait:
          if (!step_started) {
            step_started = true;
            step_deadline_s = now() + step.wait_s;
            return;
          }
          if (now() + 1e-9 < step_deadline_s) return;
          break;
        case ArmStep::Kind::kCall: {
          // The call may append steps; take it out of the queue first.
          auto call = std::move(step.call);
          arm_steps.pop_front();
          step_started = false;
          if (std::optional<std::string> failure = call()) {
            arm_steps.clear();
            arm_progress = Progress::failed(*failure);
            return;
          }
          continue;
        }
      }
      arm_steps.pop_front();
      step_started = false;
    }
  }

  // The vacuum sensor tells when a carried part is lost.
  void watchHeldPart() {
    if (carrying_part_id.empty()) return;
    if (!world.isHolding()) {
      logger()->warn("t={:.1f}s: lost {} while carrying it", now(), carrying_part_id);
      part_logs[carrying_part_id].dropped = true;
      carrying_part_id.clear();
      collision.detachPart();
    }
  }

  // "what: reason (details)" for an arm planner's failure.
  static std::string armFailure(const std::string& what, planning::ArmFailure failure,
                                const std::string& message) {
    return what + ": " + std::string(planning::toString(failure)) +
           (message.empty() ? "" : " (" + message + ")");
  }

  Progress planAndQueue(const planning::ArmConfig& goal, const std::string& what) {
    prepareCollisionModel(navigator.estimate());
    planning::ArmPlanRequest request;
    request.start = armConfig();
    request.goal = goal;
    request.time_limit_s = options.arm_plan_time_limit_s;
    request.seed = nextPlanSeed();
    const planning::ArmPlanResult result = planner.plan(request);
    if (!result.ok()) return Progress::failed(armFailure(what, result.failure, result.message));
    queueTrajectory(planning::toSimTrajectory(timing.time(result.path)));
    return Progress::running();
  }

  void queueTrajectory(sim::JointTrajectory trajectory) {
    ArmStep step;
    step.kind = ArmStep::Kind::kTrajectory;
    step.trajectory = std::move(trajectory);
    arm_steps.push_back(std::move(step));
  }

  void beginArmActivity(const std::string& name) {
    arm_steps.clear();
    step_started = false;
    arm_progress = Progress::running();
    arm_activity = name;
  }

  // ------------------------------------------------------------------------------- detection
  enum class DetectState { kIdle, kWaitingOperator, kAwaitingAcceptance };

  std::string bodyNameOf(int body_id) const {
    for (const sim::SceneBody& body : world.sceneGeometry().bodies) {
      if (body.id == body_id) return body.name;
    }
    return {};
  }

  void captureRequestFrame() {
    const Eigen::Isometry3d X_WC = world.framePose("camera_optical_frame");
    sensors.sync(world.sceneGeometry());
    request_body_ids.clear();
    sensors.renderRgbd(X_WC, now(), request_frame, &request_body_ids);
    request_frame.frame_number = ++frame_counter;
    last_frame_valid = true;
  }

  // A new search at a view point: the frame goes into the tray map first, and the operator is
  // asked only when the map shows something in view that may be a part of the class.
  void startSearch(sim::PartClass part_class) {
    captureRequestFrame();
    const Eigen::Isometry3d X_WC = estimatedCameraPose();
    tray_map.integrate(request_frame.depth_m, request_frame.intrinsics, X_WC);
    const std::vector<perception::TrayBlob> blobs = tray_map.blobs();
    if (logger()->should_log(spdlog::level::debug)) {
      for (const perception::TrayBlob& b : blobs) {
        if (!perception::blobInView(b, scenario.tray.floor_top_z_m, X_WC, request_frame.intrinsics,
                                    -10.0)) {
          continue;
        }
        logger()->debug(
            "t={:.1f}s: in view: blob at ({:.3f}, {:.3f}) {:.3f} x {:.3f} (at most {:.3f} x "
            "{:.3f}), top {:.4f} m; may hold {}: {}",
            now(), b.center_W.x(), b.center_W.y(), b.length_m, b.width_m, b.max_length_m,
            b.max_width_m, b.top_height_m, sim::toString(part_class),
            perception::blobMayHold(b, tracker.model(part_class), all_models));
      }
    }
    if (!tray_map_distrusted.count(part_class) && !mayBeInView(part_class, X_WC, blobs)) {
      const std::string view_point = nearestViewPoint();
      exhausted_view_points.insert({view_point, part_class});
      ++depth_skips;
      finishDetection(Progress::failed(
          "not_detected: no " + std::string(sim::toString(part_class)) + " in view (near " +
          view_point + "; the depth image shows nothing of its size and height)"));
      return;
    }
    openRequest(part_class, std::nullopt, /*capture=*/false);
  }

  // Whether the tray map shows, whole in the view of a camera at X_WC, something that may be a
  // part of the class. The operator must see every init point 4 px inside the image, but a
  // missed part costs a whole new search and a wrong question only the operator's answer, so a
  // blob whose extent is known may reach a little past that. A blob of unknown extent must keep
  // clear of the edge: there the image cut it.
  bool mayBeInView(sim::PartClass part_class, const Eigen::Isometry3d& X_WC,
                   const std::vector<perception::TrayBlob>& blobs) const {
    constexpr double kKnownExtentMarginPx = -6.0, kUnknownExtentMarginPx = 6.0;
    const perception::ObjectModel& model = tracker.model(part_class);
    const auto init_heights = perception::initPointHeights(model);
    for (const perception::TrayBlob& blob : blobs) {
      const double margin_px =
          std::isinf(blob.max_length_m) ? kUnknownExtentMarginPx : kKnownExtentMarginPx;
      if (perception::blobMayHold(blob, model, all_models) &&
          perception::blobInView(blob, scenario.tray.floor_top_z_m, X_WC,
                                 sensors.camera().options().intrinsics, margin_px,
                                 init_heights.first, init_heights.second)) {
        return true;
      }
    }
    return false;
  }

  // The camera at a view point, with the arm in the viewing configuration.
  Eigen::Isometry3d viewPointCamera(const sim::Pose2& view_pose) const {
    return planning::toIsometry(view_pose) *
           kinematics.cameraPose(toArmConfig(scenario.look_at_table_rad));
  }

  void openRequest(sim::PartClass part_class, std::optional<std::string> rejection,
                   bool capture = true) {
    if (capture) captureRequestFrame();
    const perception::ObjectModel& model = tracker.model(part_class);
    request = OperatorRequestInfo{};
    request.request_id = ++request_counter;
    request.frame_number = request_frame.frame_number;
    request.part_class = part_class;
    for (const perception::InitPoint& point : model.init_points) {
      request.point_labels.push_back(point.label);
    }
    request.picture_path = model.picture_path;
    request.last_rejection = std::move(rejection);
    ++operator_requests;
    detect_state = DetectState::kWaitingOperator;
    request_open_time_s = now();
    auto_answer_time_s = options.auto_operator ? now() + options.operator_reaction_time_s
                                               : std::numeric_limits<double>::infinity();
    logger()->debug("t={:.1f}s: operator request {} for {} on frame {}", now(), request.request_id,
                    sim::toString(part_class), request.frame_number);
  }

  // The parts of the class a person at the screen could click: on the tray, not given up,
  // well visible in the request's frame.
  struct Visible {
    sim::PartState state;
    Eigen::Isometry3d X_CO;
    int pixels = 0;
  };
  std::vector<Visible> visibleParts(std::optional<sim::PartClass> only_class) const {
    std::map<std::string, int> pixel_count;
    std::map<int, std::string> names;
    for (const sim::SceneBody& body : world.sceneGeometry().bodies) {
      if (body.kind == sim::BodyKind::kPart) names[body.id] = body.name;
    }
    for (std::int32_t id : request_body_ids) {
      if (id < 0) continue;
      auto it = names.find(id);
      if (it != names.end()) ++pixel_count[it->second];
    }
    const std::vector<sim::PartScore> scores =
        sim::scoreParts(scenario, world.catalog(), world.partStates());
    std::set<std::string> on_tray;
    for (const sim::PartScore& score : scores) {
      if (score.location == sim::PartLocation::kInTray) on_tray.insert(score.id);
    }
    const Eigen::Isometry3d X_CW = request_frame.X_WC_true.inverse();
    std::vector<Visible> visible;
    for (const sim::PartState& part : world.partStates()) {
      if (only_class && part.part_class != *only_class) continue;
      if (!on_tray.count(part.id)) continue;
      auto log = part_logs.find(part.id);
      if (log != part_logs.end() && log->second.given_up) continue;
      const int pixels = pixel_count.count(part.id) ? pixel_count.at(part.id) : 0;
      const Eigen::Isometry3d X_CO = X_CW * part.X_WO;
      // Every init point must be in view for the operator to click it.
      const perception::ObjectModel& model = tracker.model(part.part_class);
      bool in_view = pixels >= 300;
      for (const perception::InitPoint& point : model.init_points) {
        const Eigen::Vector3d p_C = X_CO * point.p_O;
        if (p_C.z() <= 0.05) {
          in_view = false;
          break;
        }
        const perception::ImagePoint uv = perception::project(request_frame.intrinsics, p_C);
        if (uv.u < 4 || uv.v < 4 || uv.u > request_frame.intrinsics.width - 4 ||
            uv.v > request_frame.intrinsics.height - 4) {
          in_view = false;
          break;
        }
      }
      if (in_view) visible.push_back({part, X_CO, pixels});
    }
    return visible;
  }

  void updateDetection() {
    if (detect_state != DetectState::kWaitingOperator || !detect_progress.isRunning()) return;
    if (now() + 1e-9 < auto_answer_time_s) return;
    answerAutomatically();
  }

  void answerAutomatically() {
    if (detect_state == DetectState::kAwaitingAcceptance && last_tracking &&
        last_tracking->accepted) {
      accept();
      return;
    }
    if (detect_state != DetectState::kWaitingOperator) {
      throw OperatorStateError("no operator request is pending");
    }
    operator_time_s += now() - request_open_time_s;
    const sim::PartClass part_class = request.part_class;
    std::vector<Visible> candidates = visibleParts(part_class);
    if (candidates.empty()) {
      // The operator sees no part of the class from here: this view point is done for it.
      const std::string view_point = nearestViewPoint();
      exhausted_view_points.insert({view_point, part_class});
      finishDetection(Progress::failed("not_detected: no " +
                                       std::string(sim::toString(part_class)) + " in view (near " +
                                       view_point + ")"));
      return;
    }
    // A person picks the part nearest to the robot (the shortest trip).
    const sim::Pose2 base = world.trueBasePose();
    std::sort(candidates.begin(), candidates.end(), [&](const Visible& a, const Visible& b) {
      const auto da = std::hypot(a.state.X_WO.translation().x() - base.x,
                                 a.state.X_WO.translation().y() - base.y);
      const auto db = std::hypot(b.state.X_WO.translation().x() - base.x,
                                 b.state.X_WO.translation().y() - base.y);
      return da != db ? da < db : a.state.id < b.state.id;
    });
    const Visible& chosen = candidates.front();
    std::vector<perception::DecoyPart> decoys;
    for (const Visible& other : visibleParts(std::nullopt)) {
      if (other.state.id == chosen.state.id) continue;
      decoys.push_back({&tracker.model(other.state.part_class), other.X_CO});
    }
    const perception::OperatorAnswer answer = simulated_operator.click(
        tracker.model(part_class), chosen.X_CO, request_frame.intrinsics, decoys);
    std::vector<ClickPoint> clicks;
    for (const perception::ImagePoint& p : answer.points) clicks.push_back({p.u, p.v});
    const OperatorTracking outcome = trackClicks(clicks, /*with_overlay=*/false);
    if (answer.fault != perception::OperatorFault::kNone) {
      ++operator_faults;
      if (outcome.accepted) ++operator_faults_accepted;
    }
    if (outcome.accepted) {
      accept();
    } else if (detect_progress.isRunning()) {
      retryRequest(outcome.rejection_reason);
    }
  }

  OperatorTracking trackClicks(const std::vector<ClickPoint>& clicks, bool with_overlay) {
    std::vector<perception::ImagePoint> points;
    for (const ClickPoint& c : clicks) points.push_back({c.u, c.v});
    const perception::TrackResult result = tracker.track(request_frame, request.part_class, points);
    OperatorTracking outcome;
    outcome.accepted = result.accepted();
    outcome.rejection_reason = result.reason;
    outcome.X_CO = result.X_CO;
    outcome.X_WO = perception::objectPoseInWorld(estimatedCameraPose(), result.X_CO);
    outcome.projection_error = result.projection_error_deg;
    outcome.valid_edge_share = result.valid_edge_share;
    if (with_overlay) {
      outcome.overlay_png =
          tracker.overlayPng(request_frame, request.part_class, result.X_CO, points);
    }
    ++operator_answers;
    if (outcome.accepted) {
      detect_state = DetectState::kAwaitingAcceptance;
      request.awaiting_acceptance = true;
    } else {
      ++operator_rejections;
      request.last_rejection = outcome.rejection_reason;
    }
    last_tracking = outcome;
    return outcome;
  }

  void retryRequest(const std::string& reason) {
    if (operator_answers >= options.max_operator_answers) {
      finishDetection(Progress::failed("not_detected: the operator's " +
                                       std::to_string(operator_answers) +
                                       " answers were rejected (last: " + reason + ")"));
      return;
    }
    openRequest(request.part_class, reason);
  }

  void accept() {
    if (detect_state != DetectState::kAwaitingAcceptance || !last_tracking) {
      throw OperatorStateError("there is no tracked pose to accept");
    }
    detection.part_class = request.part_class;
    detection.X_WO = last_tracking->X_WO;
    detection.part_id = identifyPart(detection);
    logger()->debug("t={:.1f}s: detected {} near {}", now(), detection.part_id, nearestViewPoint());
    if (!detection.part_id.empty()) {
      PartLog& log = part_logs[detection.part_id];
      ++log.detections;
      if (log.first_request_time_s < 0) log.first_request_time_s = request_open_time_s;
    }
    finishDetection(Progress::succeeded());
  }

  void finishDetection(Progress progress) {
    detect_state = DetectState::kIdle;
    detect_progress = std::move(progress);
    request = OperatorRequestInfo{};
  }

  // Which part the operator chose, for the report only: the true part of the class nearest to
  // the estimate (the robot itself acts on the estimate).
  std::string identifyPart(const Detection& found) const {
    std::string best;
    double best_distance = 0.15;
    for (const sim::PartState& part : world.partStates()) {
      if (part.part_class != found.part_class) continue;
      const double d = (part.X_WO.translation() - found.X_WO.translation()).norm();
      if (d < best_distance) {
        best_distance = d;
        best = part.id;
      }
    }
    return best;
  }

  // Re-tracks a known part from the current camera pose: the prior, seen from here, gives the
  // initialisation the operator's clicks would give.
  void refineDetection(const Detection& prior) {
    const Eigen::Isometry3d X_WC = world.framePose("camera_optical_frame");
    sensors.sync(world.sceneGeometry());
    sensors.renderRgbd(X_WC, now(), request_frame, nullptr);
    request_frame.frame_number = ++frame_counter;
    last_frame_valid = true;
    const Eigen::Isometry3d X_CO_predicted = estimatedCameraPose().inverse() * prior.X_WO;
    const perception::ObjectModel& model = tracker.model(prior.part_class);
    std::vector<perception::ImagePoint> points;
    for (const perception::InitPoint& point : model.init_points) {
      points.push_back(perception::project(request_frame.intrinsics, X_CO_predicted * point.p_O));
    }
    detection = prior;
    if (tracker.validateClicks(request_frame, prior.part_class, points).empty()) {
      const perception::TrackResult result = tracker.track(request_frame, prior.part_class, points);
      if (result.accepted()) {
        detection.X_WO = perception::objectPoseInWorld(estimatedCameraPose(), result.X_CO);
      } else {
        logger()->info("t={:.1f}s: refining {} failed ({}); keeping the prior estimate", now(),
                       prior.part_id, result.reason);
      }
    }
    detect_state = DetectState::kIdle;
    detect_progress = Progress::succeeded();
  }

  std::string nearestViewPoint() const {
    const sim::Pose2 here = navigator.estimate();
    std::string best;
    double best_distance = std::numeric_limits<double>::infinity();
    for (const auto& [id, view] : scenario.view_points) {
      const double d = std::hypot(view.pose.x - here.x, view.pose.y - here.y);
      if (d < best_distance) {
        best_distance = d;
        best = id;
      }
    }
    return best;
  }

  int bodyIdOf(const std::string& name) const {
    if (name.empty()) return -1;
    for (const sim::SceneBody& body : world.sceneGeometry().bodies) {
      if (body.name == name) return body.id;
    }
    return -1;
  }

  // The planners see the static scene and the parts (as the depth camera would) with the base
  // where localisation puts it.
  void prepareCollisionModel(const sim::Pose2& base) {
    collision.setScene(world.sceneGeometry());
    collision.setBasePose(base);
  }

  planning::Reachability reachability(const Detection& target, const sim::Pose2& base) {
    prepareCollisionModel(base);
    planning::Reachability r =
        grasp_planner.isReachable(target.X_WO, part_geometries.at(target.part_class),
                                  bodyIdOf(target.part_id), base, armConfig());
    if (!r.reachable) {
      logger()->debug("{} not reachable from ({:.3f}, {:.3f}, {:.3f}): {}", target.part_id, base.x,
                      base.y, base.yaw, r.message);
    }
    return r;
  }

  void queueSegment(const planning::ArmSegment& segment) {
    queueTrajectory(planning::toSimTrajectory(segment.trajectory));
  }

  void queueVacuum(bool on) {
    ArmStep step;
    step.kind = ArmStep::Kind::kVacuum;
    step.vacuum_on = on;
    arm_steps.push_back(std::move(step));
  }

  void queueWait(double seconds) {
    ArmStep step;
    step.kind = ArmStep::Kind::kWait;
    step.wait_s = seconds;
    arm_steps.push_back(std::move(step));
  }

  void queueCall(std::function<std::optional<std::string>()> call) {
    ArmStep step;
    step.kind = ArmStep::Kind::kCall;
    step.call = std::move(call);
    arm_steps.push_back(std::move(step));
  }

  // Algorithm 2: pre-grasp, approach, suction, retreat, safe pose (orientation-constrained).
  void startGrasp(const Detection& target) {
    beginArmActivity("grasp");
    if (world.isHolding()) {
      arm_progress = Progress::failed("grasp: already holding a part");
      return;
    }
    if (!target.part_id.empty()) ++part_logs[target.part_id].attempts;
    prepareCollisionModel(navigator.estimate());
    planning::GraspRequest request;
    request.X_WO = target.X_WO;
    request.part = part_geometries.at(target.part_class);
    request.part_body_id = bodyIdOf(target.part_id);
    request.q_start = armConfig();
    const planning::GraspPlan plan = grasp_planner.plan(request);
    if (logger()->should_log(spdlog::level::debug)) {
      // The true pose is for the log only: the robot acts on the tracker's estimate.
      const auto truth = world.partState(target.part_id);
      const Eigen::Vector3d e = target.X_WO.translation();
      const Eigen::Vector3d t =
          truth ? Eigen::Vector3d(truth->X_WO.translation()) : Eigen::Vector3d::Zero();
      const sim::Pose2 b = navigator.estimate(), bt = world.trueBasePose();
      logger()->debug(
          "t={:.1f}s: grasp {} at ({:.4f}, {:.4f}, {:.4f}), truth ({:.4f}, {:.4f}, "
          "{:.4f}); base ({:.4f}, {:.4f}, {:.4f}), truth ({:.4f}, {:.4f}, {:.4f}); "
          "plan {}",
          now(), target.part_id, e.x(), e.y(), e.z(), t.x(), t.y(), t.z(), b.x, b.y, b.yaw, bt.x,
          bt.y, bt.yaw, plan.ok() ? "ok" : plan.message);
    }
    if (!plan.ok()) {
      arm_progress = Progress::failed(armFailure("grasp", plan.failure, plan.message));
      return;
    }
    std::vector<planning::ArmSegment> after_suction;
    for (const planning::ArmSegment& segment : plan.segments) {
      if (segment.name == "to_pregrasp" || segment.name == "approach") {
        queueSegment(segment);
      } else {
        after_suction.push_back(segment);
      }
    }
    queueVacuum(true);
    queueWait(0.3);
    // The vacuum sensor decides: held, lift through the retreat and to the safe pose; not held,
    // release and retreat empty, then fail so the tree tries again.
    const Eigen::Isometry3d X_EO = plan.X_EO;
    queueCall([this, X_EO, target, after_suction]() -> std::optional<std::string> {
      const std::optional<std::string> held = world.heldPartId();
      if (!held) {
        queueVacuum(false);
        for (const planning::ArmSegment& segment : after_suction) {
          if (segment.name == "retreat") queueSegment(segment);
        }
        queueCall([]() -> std::optional<std::string> {
          return std::string("grasp: suction_failed (the vacuum sensor reads no part)");
        });
        return std::nullopt;
      }
      carrying_part_id = *held;
      tray_map.clearPart(target.X_WO, tracker.model(target.part_class), 0.02);
      carrying_class = target.part_class;
      carrying_X_EO = X_EO;
      collision.attachPart(part_geometries.at(target.part_class).shapes_O, X_EO, bodyIdOf(*held));
      for (const planning::ArmSegment& segment : after_suction) queueSegment(segment);
      queueCall([this]() -> std::optional<std::string> {
        if (!world.isHolding()) return std::string("grasp: the part was lost while lifting");
        return std::nullopt;
      });
      return std::nullopt;
    });
  }

  // Spots on a grid over the bin floor, one cell per part with room around it, starting at the
  // cell after the last part released there: parts that do not land on each other stay put.
  static std::vector<Eigen::Vector2d> releaseSpots(const sim::BinSpec& bin,
                                                   const planning::PartGeometry& part,
                                                   int already_placed) {
    Eigen::Vector2d half_part = Eigen::Vector2d::Zero();
    for (const sim::Shape& shape : part.shapes_O) {
      const Eigen::Vector2d c = shape.X_BS.translation().head<2>();
      const Eigen::Vector2d h = shape.half_extents_m.head<2>();
      half_part = half_part.cwiseMax((c.cwiseAbs() + h));
    }
    const double gap = 0.03;
    const Eigen::Vector2d inner(bin.size_m.x() - 2.0 * bin.wall_thickness_m - 2.0 * gap,
                                bin.size_m.y() - 2.0 * bin.wall_thickness_m - 2.0 * gap);
    const int cols = std::max(1, static_cast<int>(inner.x() / (2.0 * half_part.x() + gap)));
    const int rows = std::max(1, static_cast<int>(inner.y() / (2.0 * half_part.y() + gap)));
    const Eigen::Vector2d pitch(inner.x() / cols, inner.y() / rows);
    std::vector<Eigen::Vector2d> cells;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        cells.emplace_back(-0.5 * inner.x() + (c + 0.5) * pitch.x(),
                           -0.5 * inner.y() + (r + 0.5) * pitch.y());
    std::vector<Eigen::Vector2d> spots;
    const int n = static_cast<int>(cells.size());
    for (int k = 0; k < std::min(n, 6); ++k) spots.push_back(cells[(already_placed + k) % n]);
    return spots;
  }

  // Place: a level release inside the class's bin, vacuum off, check the part left the cup, and
  // back to the viewing configuration for the drive.
  void startPlace(const std::string& bin_id) {
    beginArmActivity("place");
    const sim::BinSpec* bin = scenario.bin(bin_id);
    if (bin == nullptr) {
      arm_progress = Progress::failed("place: unknown bin \"" + bin_id + "\"");
      return;
    }
    if (!world.isHolding() || carrying_part_id.empty()) {
      arm_progress = Progress::failed("place: not_holding (the part was dropped)");
      return;
    }
    prepareCollisionModel(navigator.estimate());
    planning::PlaceRequest request;
    request.X_W_bin = planning::toIsometry(bin->pose);
    request.bin_size_m = bin->size_m;
    request.part = part_geometries.at(carrying_class);
    request.X_EO = carrying_X_EO;
    request.part_body_id = bodyIdOf(carrying_part_id);
    request.q_start = armConfig();
    request.release_spots_m = releaseSpots(*bin, request.part, placed_per_bin[bin->id]);
    collision.detachPart();  // the place planner attaches it for its call
    const planning::PlacePlan plan = place_planner.plan(request);
    collision.attachPart(request.part.shapes_O, carrying_X_EO, request.part_body_id);
    if (!plan.ok()) {
      arm_progress = Progress::failed(armFailure("place", plan.failure, plan.message));
      return;
    }
    for (const planning::ArmSegment& segment : plan.segments) queueSegment(segment);
    const std::string part_id = carrying_part_id;
    // Releasing on purpose: the vacuum watch must not take it for a drop.
    queueCall([this]() -> std::optional<std::string> {
      carrying_part_id.clear();
      return std::nullopt;
    });
    queueVacuum(false);
    queueWait(0.8);
    queueCall([this, part_id, placed_key = bin->id]() -> std::optional<std::string> {
      if (world.isHolding())
        return std::string("place: release_failed (the part stayed on the cup)");
      collision.detachPart();
      part_logs[part_id].release_time_s = now();
      ++placed_per_bin[placed_key];
      if (const auto truth = world.partState(part_id)) {  // for the log only
        const Eigen::Vector3d p = truth->X_WO.translation();
        logger()->debug("t={:.1f}s: released {}, it is at ({:.3f}, {:.3f}, {:.3f}) (truth)", now(),
                        part_id, p.x(), p.y(), p.z());
      }
      const Progress back =
          planAndQueue(toArmConfig(scenario.look_at_table_rad), "place: back to the view pose");
      if (!back.isRunning()) {
        logger()->info("t={:.1f}s: {}; the arm stays above the bin", now(), back.reason);
      }
      return std::nullopt;
    });
  }

  sim::World& world;
  sim::Sensors& sensors;
  SimRobotOptions options;
  const sim::Scenario& scenario;
  planning::Kinematics kinematics;
  planning::CollisionModel collision;
  planning::ArmPlanner planner;
  planning::TrajectoryTiming timing;
  std::map<sim::PartClass, planning::PartGeometry> part_geometries;
  planning::GraspPlanner grasp_planner;
  planning::PlacePlanner place_planner;
  perception::Tracker tracker;
  perception::SimulatedOperator simulated_operator;
  planning::Navigator navigator;
  sim::ObstacleScheduler obstacle_scheduler;
  bool drive_unannounced = false;  // the drive's first plan has not been shown to the scheduler

  std::vector<sim::LaserScan> scans;
  double next_laser_time_s = 0.0;
  bool navigating = false;
  double nav_started_s = 0.0;
  Progress nav_progress;

  std::deque<ArmStep> arm_steps;
  bool step_started = false;
  double step_deadline_s = 0.0;
  Progress arm_progress;
  std::string arm_activity;
  std::map<std::string, int> placed_per_bin;  // releases so far, to spread the parts
  std::string carrying_part_id;
  sim::PartClass carrying_class = sim::PartClass::kCoverPlateA;
  Eigen::Isometry3d carrying_X_EO = Eigen::Isometry3d::Identity();
  std::uint64_t plan_counter = 0;

  DetectState detect_state = DetectState::kIdle;
  Progress detect_progress;
  Detection detection;
  sim::RgbdFrame request_frame;
  bool last_frame_valid = false;
  std::vector<std::int32_t> request_body_ids;
  std::uint64_t frame_counter = 0;
  std::uint64_t request_counter = 0;
  OperatorRequestInfo request;
  double request_open_time_s = 0.0;
  double auto_answer_time_s = 0.0;
  std::optional<OperatorTracking> last_tracking;
  int operator_answers = 0;
  std::set<std::pair<std::string, sim::PartClass>> exhausted_view_points;
  // What the robot's own depth images showed of the tray, and the classes it no longer trusts
  // them for (every view point was searched in vain).
  perception::TrayMap tray_map;
  std::vector<const perception::ObjectModel*> all_models;
  std::set<sim::PartClass> tray_map_distrusted;
  int depth_skips = 0;

  std::map<std::string, PartLog> part_logs;
  double operator_time_s = 0.0;
  int operator_requests = 0;
  int operator_rejections = 0;
  int operator_faults = 0;           // wrong answers the simulated operator gave
  int operator_faults_accepted = 0;  // of those, the ones the quality gate let through
};

SimRobot::SimRobot(sim::World& world, sim::Sensors& sensors, SimRobotOptions options)
    : impl_(std::make_unique<Impl>(world, sensors, std::move(options))) {}

SimRobot::~SimRobot() = default;

void SimRobot::update(double dt_s) { impl_->update(dt_s); }

sim::Pose2 SimRobot::estimatedBasePose() const { return impl_->navigator.estimate(); }

std::vector<NamedPose> SimRobot::viewPoints(std::optional<sim::PartClass> for_class) const {
  Impl& impl = *impl_;
  std::vector<NamedPose> open;
  for (const auto& [id, view] : impl.scenario.view_points) {
    if (for_class && impl.exhausted_view_points.count({id, *for_class})) continue;
    open.push_back({id, view.pose});
  }
  if (!for_class) return open;
  // Every view point was searched in vain: start over (parts may have fallen back in view), and
  // ask the operator everywhere, whatever the depth images showed.
  if (open.empty()) {
    for (const auto& [id, view] : impl.scenario.view_points) {
      impl.exhausted_view_points.erase({id, *for_class});
      open.push_back({id, view.pose});
    }
    impl.tray_map_distrusted.insert(*for_class);
    return open;
  }
  if (impl.tray_map_distrusted.count(*for_class)) return open;
  // First where the tray map shows something that may be a part of the class, whole in view;
  // then where it has never seen the floor; then the rest.
  std::vector<NamedPose> showing, unseen;
  const sim::CameraIntrinsics intrinsics = impl.sensors.camera().options().intrinsics;
  const std::vector<perception::TrayBlob> blobs = impl.tray_map.blobs();
  for (const NamedPose& view : open) {
    const Eigen::Isometry3d X_WC = impl.viewPointCamera(view.pose);
    if (impl.mayBeInView(*for_class, X_WC, blobs)) {
      showing.push_back(view);
    } else if (impl.tray_map.unobservedAreaInView(X_WC, intrinsics, 20.0) >= 0.01) {
      unseen.push_back(view);
    }
  }
  if (!showing.empty()) return showing;
  if (!unseen.empty()) return unseen;
  return open;
}

std::vector<NamedPose> SimRobot::candidateBasePoses() const {
  std::vector<NamedPose> poses;
  for (const auto& [id, candidate] : impl_->scenario.candidate_base_poses) {
    poses.push_back({id, candidate.pose});
  }
  return poses;
}

std::optional<sim::Pose2> SimRobot::namedBasePose(const std::string& id) const {
  if (const sim::BinSpec* bin = impl_->scenario.bin(id)) {
    return impl_->scenario.basePose(bin->place_pose_id);
  }
  return impl_->scenario.basePose(id);
}

void SimRobot::startNavigation(const sim::Pose2& goal) {
  impl_->navigator.start(goal);
  impl_->navigating = true;
  impl_->drive_unannounced = true;
  impl_->nav_started_s = impl_->now();
  impl_->nav_progress = Progress::running();
}

void SimRobot::teleportBase(const sim::Pose2& pose) {
  cancelNavigation();
  impl_->world.setBasePose(pose);
  impl_->navigator.initializePose(pose, 0.01, 0.005);
}

Progress SimRobot::navigationProgress() { return impl_->nav_progress; }

void SimRobot::cancelNavigation() {
  impl_->navigator.cancel();
  impl_->navigating = false;
  impl_->nav_progress = Progress{};
}

void SimRobot::startLookAtTable() {
  impl_->beginArmActivity("look_at_table");
  const planning::ArmConfig goal = toArmConfig(impl_->scenario.look_at_table_rad);
  if ((impl_->armConfig() - goal).cwiseAbs().maxCoeff() < 1e-3) return;  // already there
  const Progress planned = impl_->planAndQueue(goal, "look_at_table");
  if (!planned.isRunning()) impl_->arm_progress = planned;
}

Progress SimRobot::armProgress() { return impl_->arm_progress; }

void SimRobot::cancelArm() {
  impl_->arm_steps.clear();
  impl_->step_started = false;
  impl_->arm_progress = Progress{};
  // Hold the arm where it is now.
  impl_->world.setArmPositions(impl_->world.armJointPositions());
}

bool SimRobot::isHolding() const { return impl_->world.isHolding(); }

std::optional<std::string> SimRobot::binOfHeldPart() const {
  // As Place sees it: a part stuck on the cup after a release is not carried any more.
  if (!impl_->world.isHolding() || impl_->carrying_part_id.empty()) return std::nullopt;
  for (const sim::BinSpec& bin : impl_->scenario.bins) {
    if (bin.part_class == impl_->carrying_class) return bin.id;
  }
  return std::nullopt;
}

void SimRobot::startDetection(sim::PartClass part_class, const std::optional<Detection>& prior) {
  impl_->detect_progress = Progress::running();
  impl_->last_tracking.reset();
  impl_->operator_answers = 0;
  if (prior) {
    impl_->refineDetection(*prior);
    return;
  }
  impl_->startSearch(part_class);
}

Progress SimRobot::detectionProgress() { return impl_->detect_progress; }

Detection SimRobot::detection() const { return impl_->detection; }

void SimRobot::cancelDetection() {
  impl_->detect_state = Impl::DetectState::kIdle;
  impl_->detect_progress = Progress{};
  impl_->request = OperatorRequestInfo{};
}

void SimRobot::giveUpPart(const std::string& part_id, sim::PartClass part_class,
                          const std::string& reason) {
  logger()->warn("t={:.1f}s: giving up {} ({}): {}", impl_->now(),
                 part_id.empty() ? "a part" : part_id, sim::toString(part_class), reason);
  if (part_id.empty()) return;
  PartLog& log = impl_->part_logs[part_id];
  log.given_up = true;
  log.give_up_reason = reason;
}

std::optional<OperatorRequestInfo> SimRobot::operatorRequest() const {
  if (impl_->detect_state == Impl::DetectState::kIdle) return std::nullopt;
  return impl_->request;
}

OperatorTracking SimRobot::submitOperatorPoints(std::uint64_t frame_number,
                                                const std::vector<ClickPoint>& points) {
  if (impl_->detect_state == Impl::DetectState::kIdle) {
    throw OperatorStateError("no operator request is pending");
  }
  if (frame_number != impl_->request.frame_number) {
    throw OperatorStateError("frame " + std::to_string(frame_number) +
                             " is stale: the request refers to frame " +
                             std::to_string(impl_->request.frame_number));
  }
  std::vector<perception::ImagePoint> image_points;
  for (const ClickPoint& p : points) image_points.push_back({p.u, p.v});
  const std::string invalid =
      impl_->tracker.validateClicks(impl_->request_frame, impl_->request.part_class, image_points);
  if (!invalid.empty()) throw std::invalid_argument(invalid);
  impl_->detect_state = Impl::DetectState::kWaitingOperator;
  // A person's time on the request counts as operator time.
  impl_->operator_time_s += impl_->now() - impl_->request_open_time_s;
  impl_->request_open_time_s = impl_->now();
  return impl_->trackClicks(points, /*with_overlay=*/true);
}

void SimRobot::acceptOperatorResult() { impl_->accept(); }

void SimRobot::answerOperatorAutomatically() { impl_->answerAutomatically(); }

const sim::RgbdFrame* SimRobot::lastCameraFrame() const {
  return impl_->last_frame_valid ? &impl_->request_frame : nullptr;
}

const std::vector<sim::LaserScan>& SimRobot::lastScans() const { return impl_->scans; }

const planning::Navigator& SimRobot::navigator() const { return impl_->navigator; }

double SimRobot::operatorTimeS() const { return impl_->operator_time_s; }

int SimRobot::operatorRequests() const { return impl_->operator_requests; }

int SimRobot::operatorRejections() const { return impl_->operator_rejections; }
int SimRobot::operatorFaults() const { return impl_->operator_faults; }
int SimRobot::operatorFaultsAccepted() const { return impl_->operator_faults_accepted; }
int SimRobot::searchesEndedByDepth() const { return impl_->depth_skips; }

const std::map<std::string, PartLog>& SimRobot::partLogs() const { return impl_->part_logs; }

std::string SimRobot::currentActivity() const {
  if (impl_->navigating) return "navigating";
  if (impl_->arm_progress.isRunning()) return impl_->arm_activity;
  if (impl_->detect_state != Impl::DetectState::kIdle) return "waiting for the operator";
  return "idle";
}

}  // namespace evb::skills

namespace evb::skills {

void SimRobot::startGrasp(const Detection& target) { impl_->startGrasp(target); }

void SimRobot::startPlace(const std::string& bin_id) { impl_->startPlace(bin_id); }

bool SimRobot::isReachable(const Detection& target) {
  return impl_->reachability(target, impl_->navigator.estimate()).reachable;
}

bool SimRobot::isReachableFrom(const Detection& target, const sim::Pose2& base) {
  return impl_->reachability(target, base).reachable;
}

}  // namespace evb::skills
