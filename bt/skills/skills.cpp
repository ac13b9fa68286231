// The skills: each is a thin StatefulActionNode (or condition) that starts an action of the Robot
// facade, polls it on every tick of simulated time, cancels it when halted, and writes the reason
// of a failure to the blackboard.
#include "bt/skills/skills.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bt/error.h"
#include "bt/node.h"

namespace evb::bt {

sim::Pose2 Convert<sim::Pose2>::fromString(std::string_view text) {
  const std::vector<std::string_view> parts = detail::splitList(text);
  if (parts.size() != 3) {
    throw BtError("expected a base pose \"x;y;yaw\", got \"" + std::string(text) + "\"");
  }
  return {detail::parseDouble(parts[0]), detail::parseDouble(parts[1]),
          detail::parseDouble(parts[2])};
}

std::string Convert<sim::Pose2>::toString(const sim::Pose2& pose) {
  char text[96];
  std::snprintf(text, sizeof text, "%.6g;%.6g;%.6g", pose.x, pose.y, pose.yaw);
  return text;
}

}  // namespace evb::bt

namespace evb::skills {
namespace {

using bt::NodeStatus;
using bt::PortsList;

std::shared_ptr<spdlog::logger> logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto existing = spdlog::get("skills");
    return existing ? existing : spdlog::default_logger()->clone("skills");
  }();
  return instance;
}

// Writes the failure reason where the tree (and the run's log) can see it.
NodeStatus fail(bt::TreeNode& node, const std::string& reason) {
  node.config().blackboard->set(std::string(kFailureReasonKey),
                                node.registrationId() + ": " + reason);
  logger()->info("{} failed: {}", node.fullPath(), reason);
  return NodeStatus::kFailure;
}

NodeStatus fromProgress(bt::TreeNode& node, const Progress& progress) {
  switch (progress.state) {
    case Progress::State::kRunning:
      return NodeStatus::kRunning;
    case Progress::State::kSucceeded:
      return NodeStatus::kSuccess;
    case Progress::State::kFailed:
    case Progress::State::kIdle:
      return fail(node, progress.reason.empty() ? "stopped" : progress.reason);
  }
  return NodeStatus::kFailure;
}

std::optional<sim::PartClass> readClass(const bt::TreeNode& node, std::string& error) {
  auto name = node.getInput<std::string>("object_id");
  if (!name) {
    error = name.error();
    return std::nullopt;
  }
  auto part_class = sim::partClassFromString(*name);
  if (!part_class) error = "unknown object_id \"" + *name + "\"";
  return part_class;
}

/// Base of the skills: holds the robot, or nothing when registered for models only.
class SkillAction : public bt::StatefulActionNode {
 public:
  SkillAction(const std::string& name, const bt::NodeConfig& config, Robot* robot)
      : StatefulActionNode(name, config), robot_(robot) {}

 protected:
  NodeStatus onStart() final {
    if (robot_ == nullptr) return fail(*this, "no robot is attached to this tree");
    return start();
  }
  virtual NodeStatus start() = 0;
  Robot& robot() { return *robot_; }

 private:
  Robot* robot_;
};

/// NavigateTo (Algorithm 1): drives to a goal given as a pose or as a named goal id.
class NavigateTo : public SkillAction {
 public:
  using SkillAction::SkillAction;
  static PortsList providedPorts() {
    return {bt::InputPort("goal",
                          "a base pose \"x;y;yaw\" or a goal id (view point, "
                          "candidate pose, bin id)")};
  }

 protected:
  NodeStatus start() override {
    auto pose = getInput<sim::Pose2>("goal");
    std::optional<sim::Pose2> goal;
    if (pose) {
      goal = *pose;
    } else if (auto id = getInput<std::string>("goal")) {
      goal = robot().namedBasePose(*id);
      if (!goal) return fail(*this, "unknown goal id \"" + *id + "\"");
    } else {
      return fail(*this, pose.error());
    }
    robot().startNavigation(*goal);
    return onRunning();
  }
  NodeStatus onRunning() override { return fromProgress(*this, robot().navigationProgress()); }
  void onHalted() override { robot().cancelNavigation(); }
};

/// ComputePose (Algorithm 3): the closest view point, or the candidate base pose nearest to the
/// target from which it is reachable.
class ComputePose : public bt::SyncActionNode {
 public:
  ComputePose(const std::string& name, const bt::NodeConfig& config, Robot* robot)
      : SyncActionNode(name, config), robot_(robot) {}
  static PortsList providedPorts() {
    return {bt::InputPort<bool>("view_point", false, "true: the closest view point"),
            bt::InputPort<std::string>("object_id", "",
                                       "view points: only those where this class is left"),
            bt::InputPort<Detection>("target_pose", "the detected part (view_point false)"),
            bt::OutputPort<sim::Pose2>("base_pose", "the chosen base pose")};
  }

 protected:
  NodeStatus tick() override {
    if (robot_ == nullptr) return fail(*this, "no robot is attached to this tree");
    const bool view_point = getInput<bool>("view_point").value_or(false);
    const sim::Pose2 here = robot_->estimatedBasePose();
    if (view_point) {
      std::optional<sim::PartClass> for_class;
      if (auto name = getInput<std::string>("object_id"); name && !name.value().empty()) {
        for_class = sim::partClassFromString(*name);
        if (!for_class) return fail(*this, "unknown object_id \"" + *name + "\"");
      }
      const std::vector<NamedPose> poses = robot_->viewPoints(for_class);
      if (poses.empty()) return fail(*this, "the scenario has no view points");
      const NamedPose* best = &poses.front();
      for (const NamedPose& candidate : poses) {
        if (distance(candidate.pose, here) < distance(best->pose, here)) best = &candidate;
      }
      setOutput("base_pose", best->pose);
      return NodeStatus::kSuccess;
    }
    auto target = getInput<Detection>("target_pose");
    if (!target) return fail(*this, target.error());
    const std::vector<NamedPose> poses = robot_->candidateBasePoses();
    if (poses.empty()) return fail(*this, "the scenario has no candidate base poses");
    // Algorithm 3: candidates by their distance to the target, nearest first; the first one from
    // which a grasp exists wins.
    const Eigen::Vector3d p_WO = target.value().X_WO.translation();
    std::vector<std::pair<double, const NamedPose*>> ranked;
    for (const NamedPose& candidate : poses) {
      ranked.emplace_back(std::hypot(candidate.pose.x - p_WO.x(), candidate.pose.y - p_WO.y()),
                          &candidate);
    }
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first < b.first : a.second->id < b.second->id;
    });
    for (const auto& [unused, candidate] : ranked) {
      if (robot_->isReachableFrom(target.value(), candidate->pose)) {
        setOutput("base_pose", candidate->pose);
        return NodeStatus::kSuccess;
      }
    }
    robot_->partOutOfReach(target.value());
    return fail(*this, "unreachable: no candidate base pose reaches the part");
  }

 private:
  static double distance(const sim::Pose2& a, const sim::Pose2& b) {
    return std::hypot(a.x - b.x, a.y - b.y);
  }
  Robot* robot_;
};

/// LookAtTable: the arm to the viewing configuration, planned collision-free.
class LookAtTable : public SkillAction {
 public:
  using SkillAction::SkillAction;
  static PortsList providedPorts() { return {}; }

 protected:
  NodeStatus start() override {
    robot().startLookAtTable();
    return onRunning();
  }
  NodeStatus onRunning() override { return fromProgress(*this, robot().armProgress()); }
  void onHalted() override { robot().cancelArm(); }
};

/// DetectObject: the operator initialises the tracker on a part of the class (asked again on a
/// rejection); with refine="true", the known part is tracked again from where the robot is now.
class DetectObject : public SkillAction {
 public:
  using SkillAction::SkillAction;
  static PortsList providedPorts() {
    return {
        bt::InputPort<std::string>("object_id", "the part class to detect"),
        bt::InputPort<bool>("refine", false, "re-track target_pose from here without the operator"),
        bt::BidirectionalPort<Detection>("target_pose", "the detected part"),
        bt::OutputPort<std::string>("part", "the bookkeeping id of the detected part")};
  }

 protected:
  NodeStatus start() override {
    std::string error;
    const auto part_class = readClass(*this, error);
    if (!part_class) return fail(*this, error);
    std::optional<Detection> prior;
    if (getInput<bool>("refine").value_or(false)) {
      auto known = getInput<Detection>("target_pose");
      if (!known) return fail(*this, "refine needs a target_pose: " + known.error());
      prior = *known;
    }
    robot().startDetection(*part_class, prior);
    return onRunning();
  }
  NodeStatus onRunning() override {
    const NodeStatus status = fromProgress(*this, robot().detectionProgress());
    if (status == NodeStatus::kSuccess) {
      const Detection detection = robot().detection();
      setOutput("target_pose", detection);
      setOutput("part", detection.part_id);
    }
    return status;
  }
  void onHalted() override { robot().cancelDetection(); }
};

/// IsObjectReachable: a collision-free grasp of the target exists from the current base pose.
class IsObjectReachable : public bt::ConditionNode {
 public:
  IsObjectReachable(const std::string& name, const bt::NodeConfig& config, Robot* robot)
      : ConditionNode(name, config), robot_(robot) {}
  static PortsList providedPorts() {
    return {bt::InputPort<Detection>("target_pose", "the detected part")};
  }

 protected:
  NodeStatus tick() override {
    if (robot_ == nullptr) return fail(*this, "no robot is attached to this tree");
    auto target = getInput<Detection>("target_pose");
    if (!target) return fail(*this, target.error());
    return robot_->isReachable(*target) ? NodeStatus::kSuccess : NodeStatus::kFailure;
  }

 private:
  Robot* robot_;
};

/// Grasp (Algorithm 2): pre-grasp, approach, suction, retreat, then the safe pose under the
/// orientation constraint.
class Grasp : public SkillAction {
 public:
  using SkillAction::SkillAction;
  static PortsList providedPorts() {
    return {bt::InputPort<std::string>("object_id", "the part class"),
            bt::InputPort<Detection>("target_pose", "the detected part")};
  }

 protected:
  NodeStatus start() override {
    auto target = getInput<Detection>("target_pose");
    if (!target) return fail(*this, target.error());
    robot().startGrasp(*target);
    return onRunning();
  }
  NodeStatus onRunning() override { return fromProgress(*this, robot().armProgress()); }
  void onHalted() override { robot().cancelArm(); }
};

/// Place: release the held part inside the bin and check that it left the cup.
class Place : public SkillAction {
 public:
  using SkillAction::SkillAction;
  static PortsList providedPorts() {
    return {bt::InputPort<std::string>("bin_id", "the bin of the held part's class")};
  }

 protected:
  NodeStatus start() override {
    auto bin = getInput<std::string>("bin_id");
    if (!bin) return fail(*this, bin.error());
    if (!robot().isHolding()) return fail(*this, "not_holding: the part was dropped");
    robot().startPlace(*bin);
    return onRunning();
  }
  NodeStatus onRunning() override { return fromProgress(*this, robot().armProgress()); }
  void onHalted() override { robot().cancelArm(); }
};

/// IsHoldingPart: the robot holds a part (of for_bin's class, if given); writes the bin of its
/// class. A part still held when a cycle starts (its drive to the bin failed) is put away before
/// the next search.
class IsHoldingPart : public bt::ConditionNode {
 public:
  IsHoldingPart(const std::string& name, const bt::NodeConfig& config, Robot* robot)
      : ConditionNode(name, config), robot_(robot) {}
  static PortsList providedPorts() {
    return {bt::InputPort<std::string>("for_bin", "", "only a part that belongs in this bin"),
            bt::OutputPort<std::string>("bin_id", "the bin of the held part's class")};
  }

 protected:
  NodeStatus tick() override {
    if (robot_ == nullptr) return fail(*this, "no robot is attached to this tree");
    const std::optional<std::string> bin = robot_->binOfHeldPart();
    if (!bin) return NodeStatus::kFailure;
    const std::string for_bin = getInput<std::string>("for_bin").value_or("");
    if (!for_bin.empty() && for_bin != *bin) return NodeStatus::kFailure;
    setOutput("bin_id", *bin);
    return NodeStatus::kSuccess;
  }

 private:
  Robot* robot_;
};

/// GiveUpPart: records that a part is given up after its attempts, so the run goes on.
class GiveUpPart : public bt::SyncActionNode {
 public:
  GiveUpPart(const std::string& name, const bt::NodeConfig& config, Robot* robot)
      : SyncActionNode(name, config), robot_(robot) {}
  static PortsList providedPorts() {
    return {bt::InputPort<std::string>("part", "", "the part's bookkeeping id, if known"),
            bt::InputPort<std::string>("object_id", "the part class")};
  }

 protected:
  NodeStatus tick() override {
    if (robot_ == nullptr) return fail(*this, "no robot is attached to this tree");
    std::string error;
    const auto part_class = readClass(*this, error);
    if (!part_class) return fail(*this, error);
    const std::string part = getInput<std::string>("part").value_or("");
    std::string reason = "given up";
    if (auto why = config().blackboard->get<std::string>(std::string(kFailureReasonKey))) {
      reason = *why;
    }
    robot_->giveUpPart(part, *part_class, reason);
    return NodeStatus::kSuccess;
  }

 private:
  Robot* robot_;
};

}  // namespace

void registerSkills(bt::Factory& factory, Robot* robot) {
  factory.registerNodeType<NavigateTo>("NavigateTo", robot);
  factory.registerNodeType<ComputePose>("ComputePose", robot);
  factory.registerNodeType<LookAtTable>("LookAtTable", robot);
  factory.registerNodeType<DetectObject>("DetectObject", robot);
  factory.registerNodeType<IsObjectReachable>("IsObjectReachable", robot);
  factory.registerNodeType<Grasp>("Grasp", robot);
  factory.registerNodeType<Place>("Place", robot);
  factory.registerNodeType<GiveUpPart>("GiveUpPart", robot);
  factory.registerNodeType<IsHoldingPart>("IsHoldingPart", robot);
}

}  // namespace evb::skills
