// The KMR iiwa's Robot: the pieces wired together, and the few actions that need more than one.
#include "server/mission/kmr_robot.h"

#include "perception/tracker.h"
#include "server/mission/mission_log.h"
#include "server/mission/part_ledger.h"
#include "server/mission/robot_io.h"
#include "sim/profile.h"

namespace evb::mission {
namespace {

planning::NavigatorConfig navigatorConfig(const sim::RobotModel& robot, const SeedStreams& seeds) {
  planning::NavigatorConfig config;
  config.robot = planning::navRobotParams(robot);
  config.amcl.seed = seeds.seed(SeedStream::kLocalisation);
  return config;
}

}  // namespace

KmrRobot::KmrRobot(RobotIo& io, const CellKnowledge& cell, const SeedStreams& seeds,
                   PartLedger& ledger, KmrRobotOptions options)
    : io_(io),
      scenario_(cell.scenario),
      ledger_(ledger),
      planners_(io, cell.robot, cell.scenario.catalog_file, seeds,
                ArmPlannersOptions{options.arm_plan_time_limit_s}),
      tracker_(std::make_unique<perception::Tracker>(options.models_dir)),
      navigation_(io, cell.map, navigatorConfig(cell.robot, seeds), options.navigation,
                  cell.localisation_map),
      arm_(io),
      search_(cell.scenario, planners_.kinematics(), *tracker_, io.cameraIntrinsics()),
      grasp_(io, arm_, planners_, navigation_, search_, ledger, held_),
      place_(cell.scenario, io, arm_, planners_, navigation_, ledger, held_),
      detection_(io, *tracker_, planners_.kinematics(), navigation_, search_, ledger,
                 options.max_operator_answers, options.operator_mode) {
  navigation_.relocalise(scenario_.start_pose, 0.05, 0.03);
}

KmrRobot::~KmrRobot() = default;

void KmrRobot::update() {
  navigation_.update();
  const sim::ProfileScope timed(sim::ProfileSection::kArmControl);
  arm_.update();
  grasp_.watchHeldPart();
}

std::vector<skills::NamedPose> KmrRobot::viewPoints(std::optional<sim::PartClass> for_class) const {
  return search_.viewPoints(for_class);
}

std::vector<skills::NamedPose> KmrRobot::candidateBasePoses() const {
  std::vector<skills::NamedPose> poses;
  for (const auto& [id, candidate] : scenario_.candidate_base_poses) {
    poses.push_back({id, candidate.pose});
  }
  return poses;
}

std::optional<sim::Pose2> KmrRobot::namedBasePose(const std::string& id) const {
  if (const sim::BinSpec* bin = scenario_.bin(id)) return scenario_.basePose(bin->place_pose_id);
  return scenario_.basePose(id);
}

void KmrRobot::startNavigation(const sim::Pose2& goal) {
  attribution_.navigation_noted = false;
  navigation_.start(goal);
}

skills::Progress KmrRobot::navigationProgress() {
  return noted(navigation_.progress(), attribution_.navigation_noted, "navigate: ");
}

void KmrRobot::startGrasp(const skills::Detection& target) {
  attribution_.arm_noted = false;
  attribution_.part_id = target.part_id;
  working_on_ = target;
  grasp_.start(target);
}

void KmrRobot::startPlace(const std::string& bin_id) {
  attribution_.arm_noted = false;
  const sim::BinSpec* bin = scenario_.bin(bin_id);
  placing_class_ = bin != nullptr ? std::optional(bin->part_class) : std::nullopt;
  place_.start(bin_id);
}

skills::Progress KmrRobot::armProgress() {
  const skills::Progress progress = arm_.progress();
  if (progress.state == skills::Progress::State::kSucceeded && arm_.activity() == "place") {
    attribution_.part_id.clear();  // placed: later failures are not this part's
    working_on_.reset();
    if (placing_class_) ++parts_done_[*placing_class_];
    placing_class_.reset();
  }
  return noted(progress, attribution_.arm_noted, "");
}

skills::Progress KmrRobot::detectionProgress() {
  const skills::Progress progress = detection_.progress();
  if (progress.state == skills::Progress::State::kSucceeded && !attribution_.detection_noted) {
    // Once per detection: a success polled again after the part was placed names no new part.
    attribution_.detection_noted = true;
    attribution_.part_id = detection_.detection().part_id;
    working_on_ = detection_.detection();
  }
  // A search that finds nothing is no part's failure; a re-track of the current part is.
  if (!attribution_.refining) return progress;
  return noted(progress, attribution_.detection_noted, "detect: ");
}

skills::Progress KmrRobot::noted(skills::Progress progress, bool& noted,
                                 const std::string& prefix) {
  if (progress.state != skills::Progress::State::kFailed || noted) return progress;
  noted = true;
  if (attribution_.part_id.empty()) return progress;
  PartLog& log = ledger_.log(attribution_.part_id);
  log.last_failure = prefix + progress.reason;
  log.last_failure_attempt = log.attempts;
  return progress;
}

void KmrRobot::startLookAtTable() {
  attribution_.arm_noted = false;
  arm_.begin("look_at_table");
  const sim::ArmConfig goal = sim::toArmConfig(scenario_.look_at_table_rad);
  if ((io_.armJointPositions() - goal).cwiseAbs().maxCoeff() < 1e-3) return;  // already there
  std::string failure;
  if (auto trajectory = planners_.planTo(goal, navigation_.estimate(), "look_at_table", &failure)) {
    arm_.queueTrajectory(std::move(*trajectory));
  } else {
    arm_.fail(failure);
  }
}

bool KmrRobot::isReachable(const skills::Detection& target) {
  return grasp_.isReachableFrom(target, navigation_.estimate());
}

bool KmrRobot::isReachableFrom(const skills::Detection& target, const sim::Pose2& base) {
  return grasp_.isReachableFrom(target, base);
}

void KmrRobot::partOutOfReach(const skills::Detection& target) {
  search_.setAside(target.X_WO, target.part_class, PartSearch::Until::kNeighbourLeaves);
}

bool KmrRobot::isHolding() const { return io_.vacuumHolding(); }

std::optional<std::string> KmrRobot::binOfHeldPart() const {
  // As Place sees it: a part stuck on the cup after a release is not carried any more.
  if (!io_.vacuumHolding() || !held_.carrying()) return std::nullopt;
  for (const sim::BinSpec& bin : scenario_.bins) {
    if (bin.part_class == held_.part_class) return bin.id;
  }
  return std::nullopt;
}

void KmrRobot::startDetection(sim::PartClass part_class,
                              const std::optional<skills::Detection>& prior) {
  attribution_.detection_noted = false;
  attribution_.refining = prior.has_value();
  const sim::ProfileScope timed(sim::ProfileSection::kPerception);
  detection_.start(part_class, prior);
}

void KmrRobot::giveUpPart(const std::string& part_id, sim::PartClass part_class,
                          const std::string& reason) {
  // The tree names the part of its last detection, which may be one placed before this cycle's
  // search came up empty: the part given up is the one the robot is working on, if any.
  const bool working = working_on_ && working_on_->part_class == part_class;
  const std::string given_up = working && working_on_->part_id == part_id ? part_id : "";
  missionLog()->warn("t={:.1f}s: giving up {} ({}): {}", io_.time(),
                     given_up.empty() ? "a part" : given_up, sim::toString(part_class), reason);
  ++parts_done_[part_class];
  // A part left in the tray is set aside, or the next search of its class would find it again
  // first, and give it up again, for every part of the class still to collect.
  if (working && !io_.vacuumHolding()) {
    search_.setAside(working_on_->X_WO, part_class, PartSearch::Until::kEnd);
  }
  working_on_.reset();
  if (given_up.empty()) {
    ledger_.giveUpUnnamed(part_class, reason);
    return;
  }
  PartLog& log = ledger_.log(given_up);
  log.given_up = true;
  log.give_up_reason = reason;
  if (attribution_.part_id == given_up) attribution_.part_id.clear();
}

void KmrRobot::relocalise(const sim::Pose2& pose, double sigma_xy_m, double sigma_yaw_rad) {
  navigation_.relocalise(pose, sigma_xy_m, sigma_yaw_rad);
}

int KmrRobot::partsDone(sim::PartClass part_class) const {
  const auto done = parts_done_.find(part_class);
  return done == parts_done_.end() ? 0 : done->second;
}

std::string KmrRobot::currentActivity() const {
  if (navigation_.driving()) return "navigating";
  if (arm_.busy()) return arm_.activity();
  if (desk().isOpen()) return "waiting for the operator";
  return "idle";
}

}  // namespace evb::mission
