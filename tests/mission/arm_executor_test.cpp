// ArmExecutor: the arm's step queue (trajectories, vacuum, waits, calls) on a scripted robot I/O.
#include "server/mission/arm_executor.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "tests/support/fake_robot_io.h"

namespace evb::mission {
namespace {

using skills::Progress;
using testing::FakeRobotIo;
using testing::straightTrajectory;

class ArmExecutorTest : public ::testing::Test {
 protected:
  FakeRobotIo io_;
  ArmExecutor arm_{io_};
};

TEST_F(ArmExecutorTest, BeginStartsARunningActivityWithItsName) {
  EXPECT_EQ(arm_.progress().state, Progress::State::kIdle);
  EXPECT_FALSE(arm_.busy());
  arm_.begin("look_at_table");
  EXPECT_EQ(arm_.progress().state, Progress::State::kRunning);
  EXPECT_TRUE(arm_.busy());
  EXPECT_EQ(arm_.activity(), "look_at_table");
}

TEST_F(ArmExecutorTest, AnEmptyActivitySucceedsOnTheNextUpdate) {
  arm_.begin("nothing");
  EXPECT_TRUE(arm_.busy());
  arm_.update();
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
  EXPECT_FALSE(arm_.busy());
  EXPECT_TRUE(io_.trajectories().empty());
  EXPECT_TRUE(io_.vacuumCommands().empty());
}

TEST_F(ArmExecutorTest, UpdateWithoutAnActivityCommandsNothing) {
  arm_.queueTrajectory(straightTrajectory(0.5, 1.0));
  arm_.queueVacuum(true);
  arm_.update();
  EXPECT_TRUE(io_.trajectories().empty());
  EXPECT_TRUE(io_.vacuumCommands().empty());
  EXPECT_EQ(arm_.progress().state, Progress::State::kIdle);
}

TEST_F(ArmExecutorTest, ATrajectoryIsSentOnceAndItsStepWaitsUntilTheArmIsDone) {
  arm_.begin("move");
  arm_.queueTrajectory(straightTrajectory(0.5, 2.0));
  arm_.update();
  ASSERT_EQ(io_.trajectories().size(), 1u);
  EXPECT_EQ(io_.trajectories()[0].duration_s(), 2.0);
  EXPECT_TRUE(arm_.busy());
  for (int tick = 0; tick < 5; ++tick) {
    io_.advance(1.0);  // long past the duration: only the controller's "done" ends the step
    arm_.update();
  }
  EXPECT_EQ(io_.trajectories().size(), 1u) << "the trajectory must not be sent again";
  EXPECT_TRUE(arm_.busy());
  io_.finishArmTrajectory();
  arm_.update();
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
  EXPECT_EQ(io_.trajectories().size(), 1u);
}

TEST_F(ArmExecutorTest, TheVacuumIsCommandedOnlyAfterTheTrajectoryBeforeItIsDone) {
  arm_.begin("grasp");
  arm_.queueTrajectory(straightTrajectory(0.5, 1.0));
  arm_.queueVacuum(true);
  arm_.update();
  arm_.update();
  EXPECT_TRUE(io_.vacuumCommands().empty());
  io_.finishArmTrajectory();
  arm_.update();
  EXPECT_EQ(io_.vacuumCommands(), std::vector<bool>{true});
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
}

TEST_F(ArmExecutorTest, AWaitLastsItsSimTimeFromWhenItIsReached) {
  arm_.begin("release");
  arm_.queueTrajectory(straightTrajectory(0.5, 1.0));
  arm_.queueWait(0.8);
  bool called = false;
  arm_.queueCall([&]() -> std::optional<std::string> {
    called = true;
    return std::nullopt;
  });
  arm_.update();
  io_.advance(10.0);  // time spent on the trajectory does not count for the wait
  io_.finishArmTrajectory();
  arm_.update();  // the wait is reached now, at t = 10 s
  EXPECT_FALSE(called);
  io_.advance(0.5);
  arm_.update();
  EXPECT_FALSE(called);
  EXPECT_TRUE(arm_.busy());
  io_.advance(0.3);  // t = 10.8 s
  arm_.update();
  EXPECT_TRUE(called);
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
}

TEST_F(ArmExecutorTest, StepsRunInTheOrderTheyWereQueued) {
  // Each call notes how many trajectories and vacuum commands were sent before it ran.
  std::vector<std::pair<std::size_t, std::size_t>> seen;
  const auto note = [&]() -> std::optional<std::string> {
    seen.emplace_back(io_.trajectories().size(), io_.vacuumCommands().size());
    return std::nullopt;
  };
  arm_.begin("sequence");
  arm_.queueCall(note);
  arm_.queueTrajectory(straightTrajectory(0.1, 1.0));
  arm_.queueCall(note);
  arm_.queueVacuum(true);
  arm_.queueCall(note);
  arm_.queueTrajectory(straightTrajectory(0.2, 1.0));
  arm_.queueVacuum(false);
  arm_.queueCall(note);
  for (int tick = 0; tick < 20 && arm_.busy(); ++tick) {
    arm_.update();
    io_.finishArmTrajectory();
  }
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
  const std::vector<std::pair<std::size_t, std::size_t>> expected = {
      {0, 0}, {1, 0}, {1, 1}, {2, 2}};
  EXPECT_EQ(seen, expected);
  ASSERT_EQ(io_.trajectories().size(), 2u);
  EXPECT_EQ(io_.trajectories()[0].positions_rad.back()[0], 0.1);
  EXPECT_EQ(io_.trajectories()[1].positions_rad.back()[0], 0.2);
  EXPECT_EQ(io_.vacuumCommands(), (std::vector<bool>{true, false}));
}

TEST_F(ArmExecutorTest, StepsWithoutAConditionRunInTheSameUpdate) {
  int calls = 0;
  arm_.begin("instant");
  arm_.queueVacuum(true);
  arm_.queueCall([&]() -> std::optional<std::string> {
    ++calls;
    return std::nullopt;
  });
  arm_.queueVacuum(false);
  arm_.update();
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(io_.vacuumCommands(), (std::vector<bool>{true, false}));
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
}

TEST_F(ArmExecutorTest, ACallMayQueueMoreStepsThatRunAfterIt) {
  arm_.begin("place");
  arm_.queueCall([&]() -> std::optional<std::string> {
    arm_.queueTrajectory(straightTrajectory(0.7, 1.0));
    arm_.queueVacuum(false);
    return std::nullopt;
  });
  arm_.update();
  ASSERT_EQ(io_.trajectories().size(), 1u);
  EXPECT_EQ(io_.trajectories()[0].positions_rad.back()[0], 0.7);
  EXPECT_TRUE(io_.vacuumCommands().empty());
  EXPECT_TRUE(arm_.busy());
  io_.finishArmTrajectory();
  arm_.update();
  EXPECT_EQ(io_.vacuumCommands(), std::vector<bool>{false});
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
}

TEST_F(ArmExecutorTest, ACallsFailureEndsTheActivityWithItsReason) {
  arm_.begin("place");
  arm_.queueVacuum(true);
  arm_.queueCall(
      []() -> std::optional<std::string> { return std::string("place: release_failed"); });
  arm_.queueTrajectory(straightTrajectory(0.3, 1.0));
  arm_.queueVacuum(false);
  arm_.update();
  EXPECT_EQ(arm_.progress().state, Progress::State::kFailed);
  EXPECT_EQ(arm_.progress().reason, "place: release_failed");
  EXPECT_FALSE(arm_.busy());
  // The rest of the steps are dropped.
  for (int tick = 0; tick < 5; ++tick) arm_.update();
  EXPECT_TRUE(io_.trajectories().empty());
  EXPECT_EQ(io_.vacuumCommands(), std::vector<bool>{true});
  EXPECT_EQ(arm_.progress().reason, "place: release_failed");
}

TEST_F(ArmExecutorTest, AFailingCallDropsTheStepsItQueuedItself) {
  arm_.begin("grasp");
  arm_.queueCall([&]() -> std::optional<std::string> {
    arm_.queueTrajectory(straightTrajectory(0.3, 1.0));
    return std::string("grasp: no_ik");
  });
  arm_.update();
  arm_.update();
  EXPECT_EQ(arm_.progress().state, Progress::State::kFailed);
  EXPECT_EQ(arm_.progress().reason, "grasp: no_ik");
  EXPECT_TRUE(io_.trajectories().empty());
  // A new activity starts from an empty queue.
  arm_.begin("next");
  arm_.update();
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
  EXPECT_TRUE(io_.trajectories().empty());
}

TEST_F(ArmExecutorTest, FailEndsTheActivityAtOnceAndDropsItsSteps) {
  arm_.begin("grasp");
  arm_.queueTrajectory(straightTrajectory(0.3, 1.0));
  arm_.fail("grasp: no_path");
  EXPECT_EQ(arm_.progress().state, Progress::State::kFailed);
  EXPECT_EQ(arm_.progress().reason, "grasp: no_path");
  EXPECT_FALSE(arm_.busy());
  arm_.update();
  EXPECT_TRUE(io_.trajectories().empty());
  EXPECT_EQ(arm_.progress().reason, "grasp: no_path");
}

TEST_F(ArmExecutorTest, CancelHoldsTheArmDropsTheStepsAndLeavesTheProgressIdle) {
  arm_.begin("grasp");
  arm_.queueTrajectory(straightTrajectory(0.3, 1.0));
  arm_.queueVacuum(true);
  arm_.update();
  ASSERT_EQ(io_.trajectories().size(), 1u);
  arm_.cancel();
  EXPECT_EQ(io_.holdCount(), 1);
  EXPECT_EQ(arm_.progress().state, Progress::State::kIdle);
  EXPECT_TRUE(arm_.progress().reason.empty());
  EXPECT_FALSE(arm_.busy());
  io_.finishArmTrajectory();
  arm_.update();
  EXPECT_TRUE(io_.vacuumCommands().empty());
  EXPECT_EQ(io_.trajectories().size(), 1u);
  EXPECT_EQ(arm_.progress().state, Progress::State::kIdle);
}

TEST_F(ArmExecutorTest, BeginDropsTheQueuedSteps) {
  arm_.begin("first");
  arm_.queueTrajectory(straightTrajectory(0.3, 1.0));
  arm_.queueVacuum(true);
  arm_.begin("second");
  arm_.queueVacuum(false);
  arm_.update();
  EXPECT_TRUE(io_.trajectories().empty());
  EXPECT_EQ(io_.vacuumCommands(), std::vector<bool>{false});
  EXPECT_EQ(arm_.progress().state, Progress::State::kSucceeded);
  EXPECT_EQ(arm_.activity(), "second");
}

TEST_F(ArmExecutorTest, BeginDuringATrajectorySendsTheNewActivitysFirstTrajectory) {
  arm_.begin("first");
  arm_.queueTrajectory(straightTrajectory(0.3, 1.0));
  arm_.update();
  ASSERT_EQ(io_.trajectories().size(), 1u);
  arm_.begin("second");
  arm_.queueTrajectory(straightTrajectory(0.6, 1.0));
  arm_.update();
  ASSERT_EQ(io_.trajectories().size(), 2u) << "the new step must not count as already started";
  EXPECT_EQ(io_.trajectories()[1].positions_rad.back()[0], 0.6);
  EXPECT_TRUE(arm_.busy());
}

}  // namespace
}  // namespace evb::mission
