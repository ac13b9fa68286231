// The shipped CollectClass subtree (assets/trees/collect_class.xml) with the real skill nodes, on
// a scripted robot whose actions finish at once: the tree's recovery logic, not the robot's.
#include <gtest/gtest.h>

#include <string>

#include "bt/factory.h"
#include "bt/skills/robot.h"
#include "bt/skills/skills.h"

namespace evb::skills {
namespace {

// Everything succeeds, except the first `bin_drive_failures` drives to the bin.
class ScriptedRobot final : public Robot {
 public:
  int bin_drive_failures = 0;
  int detections = 0, grasps = 0, places = 0, given_up = 0;
  bool holding = false;

  sim::Pose2 estimatedBasePose() const override { return {}; }
  std::vector<NamedPose> viewPoints(std::optional<sim::PartClass>) const override {
    return {{"view", kView}};
  }
  std::vector<NamedPose> candidateBasePoses() const override { return {}; }
  std::optional<sim::Pose2> namedBasePose(const std::string& id) const override {
    if (id == "bin_cover_plate_a") return kBin;
    if (id == "view") return kView;
    return std::nullopt;
  }
  void startNavigation(const sim::Pose2& goal) override {
    const bool to_bin = goal.x == kBin.x;
    nav_ = to_bin && bin_drive_failures-- > 0 ? Progress::failed("blocked") : Progress::succeeded();
  }
  Progress navigationProgress() override { return nav_; }
  void cancelNavigation() override {}
  void startLookAtTable() override { arm_ = Progress::succeeded(); }
  void startGrasp(const Detection&) override {
    // As the mission's robot: a full cup cannot take another part.
    arm_ = holding ? Progress::failed("grasp: already holding a part") : Progress::succeeded();
    if (!holding) ++grasps;
    holding = true;
  }
  void startPlace(const std::string&) override {
    arm_ = holding ? Progress::succeeded() : Progress::failed("place: not_holding");
    if (holding) ++places;
    holding = false;
  }
  Progress armProgress() override { return arm_; }
  void cancelArm() override {}
  bool isReachable(const Detection&) override { return true; }
  bool isReachableFrom(const Detection&, const sim::Pose2&) override { return true; }
  bool isHolding() const override { return holding; }
  std::optional<std::string> binOfHeldPart() const override {
    return holding ? std::optional<std::string>("bin_cover_plate_a") : std::nullopt;
  }
  void startDetection(sim::PartClass, const std::optional<Detection>&) override {
    ++detections;
    detection_.part_class = sim::PartClass::kCoverPlateA;
    detection_.part_id = "cover_plate_a_" + std::to_string(detections);
  }
  Progress detectionProgress() override { return Progress::succeeded(); }
  Detection detection() const override { return detection_; }
  void cancelDetection() override {}
  void giveUpPart(const std::string&, sim::PartClass, const std::string&) override { ++given_up; }

 private:
  static constexpr sim::Pose2 kView{1.0, 0.0, 0.0};
  static constexpr sim::Pose2 kBin{5.0, 0.0, 0.0};
  Progress nav_, arm_;
  Detection detection_;
};

bt::NodeStatus collectTwoPlates(ScriptedRobot& robot) {
  bt::Factory factory;
  registerSkills(factory, &robot);
  factory.registerBehaviorTreeFromFile(std::string(EVB_SOURCE_ROOT) +
                                       "/assets/trees/collect_class.xml");
  auto blackboard = bt::Blackboard::create();
  blackboard->set("n_view_points", bt::Any(1));
  bt::Tree tree = factory.createTreeFromText(
      R"(<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">
           <SubTree ID="CollectClass" object_id="cover_plate_a" bin_id="bin_cover_plate_a"
                    n_attempts="3" n_objects="2"/>
         </BehaviorTree></root>)",
      blackboard);
  return tree.tickWhileRunning(10000);
}

TEST(CollectClassTree, TwoPlatesWithoutTrouble) {
  ScriptedRobot robot;
  EXPECT_EQ(collectTwoPlates(robot), bt::NodeStatus::kSuccess);
  EXPECT_EQ(robot.detections, 2);
  EXPECT_EQ(robot.places, 2);
}

// The drive to the bin fails three times in a row with a plate in the cup: the next attempt puts
// that plate away as the cycle's part, without asking for another one, and the second cycle
// collects the second plate. (Searching with a full cup lost every later part.)
TEST(CollectClassTree, APlateStillHeldAfterFailedDrivesIsPutAwayAsTheCyclesPart) {
  ScriptedRobot robot;
  robot.bin_drive_failures = 3;
  EXPECT_EQ(collectTwoPlates(robot), bt::NodeStatus::kSuccess);
  EXPECT_EQ(robot.detections, 2);
  EXPECT_EQ(robot.grasps, 2);
  EXPECT_EQ(robot.places, 2);
  EXPECT_EQ(robot.given_up, 0);
  EXPECT_FALSE(robot.holding);
}

// Two failed drives: the drive-to-bin retry gets through on the third, within the same attempt.
TEST(CollectClassTree, TheDriveToTheBinIsRetriedWithinTheAttempt) {
  ScriptedRobot robot;
  robot.bin_drive_failures = 2;
  EXPECT_EQ(collectTwoPlates(robot), bt::NodeStatus::kSuccess);
  EXPECT_EQ(robot.detections, 2);
  EXPECT_EQ(robot.places, 2);
}

}  // namespace
}  // namespace evb::skills
