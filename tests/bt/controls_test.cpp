// Control nodes: exact tick and halt order against BehaviorTree.CPP 4.x semantics.
#include <gtest/gtest.h>

#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

using testing::doc;
using testing::Recorder;
using Log = std::vector<std::string>;

class ControlsTest : public ::testing::Test {
 protected:
  Tree make(const std::string& body) { return factory->createTreeFromText(doc(body), bb); }
  Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
  Blackboard::Ptr bb = Blackboard::create();
};

TEST_F(ControlsTest, SequenceTicksInOrderAndRestartsAfterSuccess) {
  Tree t = make(R"(<Sequence><Step name="A"/><Step name="B"/><Step name="C"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick", "C:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick", "C:tick"}));
  for (const auto& n : t.nodes()) EXPECT_EQ(n->status(), NodeStatus::kIdle) << n->name();
}

TEST_F(ControlsTest, SequenceResumesAtRunningChildWithoutRetickingEarlierOnes) {
  Tree t = make(
      R"(<Sequence><Step name="A"/><Step name="B" answers="RUNNING;SUCCESS"/><Step name="C"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
  EXPECT_EQ(t.nodes()[1]->status(), NodeStatus::kSuccess);  // A keeps SUCCESS while running
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"B:tick", "C:tick"}));
}

TEST_F(ControlsTest, SequenceFailureResetsAndRestartsFromFirstChild) {
  Tree t = make(
      R"(<Sequence><Step name="A"/><Step name="B" answers="FAILURE;SUCCESS"/><Step name="C"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick", "C:tick"}));
}

TEST_F(ControlsTest, SequenceWithMemoryResumesAtFailedChild) {
  Tree t = make(
      R"(<SequenceWithMemory><Step name="A"/><Step name="B" answers="FAILURE;SUCCESS"/><Step name="C"/></SequenceWithMemory>)");
  // A completes from IDLE: the node yields (wake-up) and tickOnce ticks again at once.
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"B:tick", "C:tick"}));  // A is not ticked again
}

TEST_F(ControlsTest, SequenceWithMemoryYieldsBetweenChildrenOnExactTicks) {
  Tree t = make(R"(<SequenceWithMemory><Step name="A"/><Step name="B"/></SequenceWithMemory>)");
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"B:tick"}));
}

TEST_F(ControlsTest, ReactiveSequenceHaltsRunningChildWhenConditionFails) {
  bb->set("c", "SUCCESS");
  Tree t = make(
      R"(<ReactiveSequence><Step name="C" answers="{c}"/><Worker name="W" ticks="5"/></ReactiveSequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:start"}));
  EXPECT_EQ(t.nodes()[1]->status(), NodeStatus::kIdle);  // earlier children are reset
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:running"}));
  bb->set("c", "FAILURE");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:halted"}));
  EXPECT_EQ(t.nodes()[2]->status(), NodeStatus::kIdle);
}

TEST_F(ControlsTest, ReactiveSequenceHaltsLaterRunningSiblingWhenEarlierOneRuns) {
  bb->set("c", "SUCCESS");
  Tree t = make(
      R"(<ReactiveSequence><Step name="C" answers="{c}"/><Worker name="W" ticks="5"/></ReactiveSequence>)");
  t.tickOnce();
  rec.take();
  bb->set("c", "RUNNING");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:halted"}));
}

TEST_F(ControlsTest, FallbackStopsAtFirstSuccess) {
  Tree t = make(
      R"(<Fallback><Step name="A" answers="FAILURE"/><Step name="B"/><Step name="C"/></Fallback>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
  Tree u = make(
      R"(<Fallback><Step name="A" answers="FAILURE"/><Step name="B" answers="FAILURE"/></Fallback>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
}

TEST_F(ControlsTest, FallbackResumesAtRunningChild) {
  Tree t = make(
      R"(<Fallback><Step name="A" answers="FAILURE"/><Step name="B" answers="RUNNING;FAILURE"/><Step name="C"/></Fallback>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"B:tick", "C:tick"}));
}

TEST_F(ControlsTest, ReactiveFallbackHaltsRunningChildWhenConditionSucceeds) {
  bb->set("c", "FAILURE");
  Tree t = make(
      R"(<ReactiveFallback><Step name="C" answers="{c}"/><Worker name="W" ticks="5"/></ReactiveFallback>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:start"}));
  bb->set("c", "SUCCESS");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:halted"}));
}

TEST_F(ControlsTest, ParallelSucceedsAtThresholdAndHaltsTheRest) {
  Tree t = make(R"(<Parallel success_count="2"><Worker name="W" ticks="1"/><Step name="B"/>
                   <Step name="C" answers="RUNNING"/></Parallel>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"W:start", "B:tick", "C:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"W:running", "C:halt"}));  // B completed: not ticked again
}

TEST_F(ControlsTest, ParallelAllSuccessFailsAsSoonAsOneChildFails) {
  // success_count=-1 means all children: one failure makes success impossible.
  Tree t = make(
      R"(<Parallel success_count="-1"><Step name="A" answers="FAILURE"/><Step name="B"/></Parallel>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
}

TEST_F(ControlsTest, ParallelNegativeCountsFromTheEnd) {
  // success_count=-2 of 3 children = 2; failure_count=2.
  Tree t = make(R"(<Parallel success_count="-2" failure_count="2"><Step name="A"/>
                   <Step name="B" answers="FAILURE"/><Step name="C"/></Parallel>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick", "C:tick"}));
  // With the default failure_count=1 the first failure decides.
  Tree u = make(R"(<Parallel success_count="-2"><Step name="A"/><Step name="B" answers="FAILURE"/>
                   <Step name="C"/></Parallel>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
}

TEST_F(ControlsTest, ParallelWithImpossibleThresholdThrows) {
  Tree t = make(R"(<Parallel success_count="3"><Step name="A"/><Step name="B"/></Parallel>)");
  EXPECT_THROW(t.tickOnce(), BtError);
}

TEST_F(ControlsTest, ParallelAllWaitsForEveryChildAndCountsFailures) {
  Tree t = make(R"(<ParallelAll max_failures="1"><Step name="A" answers="FAILURE"/><Step name="B"/>
                   <Worker name="W" ticks="1"/></ParallelAll>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick", "W:start"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"W:running"}));
  Tree u = make(
      R"(<ParallelAll max_failures="2"><Step name="A" answers="FAILURE"/><Step name="B"/></ParallelAll>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kSuccess);
}

TEST_F(ControlsTest, IfThenElseBranchesAndDoesNotRecheckWhileRunning) {
  Tree t = make(R"(<IfThenElse><Step name="If"/><Step name="Then" answers="RUNNING;SUCCESS"/>
                   <Step name="Else"/></IfThenElse>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"If:tick", "Then:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"Then:tick"}));
  Tree u = make(R"(<IfThenElse><Step name="If" answers="FAILURE"/><Step name="Then"/>
                   <Step name="Else" answers="FAILURE"/></IfThenElse>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"If:tick", "Else:tick"}));
  Tree v =
      make(R"(<IfThenElse><Step name="If" answers="FAILURE"/><Step name="Then"/></IfThenElse>)");
  EXPECT_EQ(v.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"If:tick"}));
}

TEST_F(ControlsTest, WhileDoElseRechecksAndHaltsTheOtherBranch) {
  bb->set("c", "SUCCESS");
  Tree t = make(R"(<WhileDoElse><Step name="C" answers="{c}"/><Worker name="Do" ticks="5"/>
                   <Worker name="Else" ticks="5"/></WhileDoElse>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "Do:start"}));
  bb->set("c", "FAILURE");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "Do:halted", "Else:start"}));
}

TEST_F(ControlsTest, AllChildrenSkippedMakesTheParentSkipped) {
  Tree t = make(
      R"(<Sequence><Step name="A" _skipIf="true"/><Step name="B" _skipIf="1 == 1"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSkipped);
  EXPECT_TRUE(rec.take().empty());
  EXPECT_EQ(t.nodes()[1]->status(), NodeStatus::kIdle);  // a skipped leaf stays IDLE
  // A parent counts a skipped child as done and goes on; the skipped sequence is reset with it.
  Tree u = make(R"(<Sequence><Sequence name="Inner"><Step name="A" _skipIf="true"/></Sequence>
                   <Step name="B"/></Sequence>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"B:tick"}));
  for (const auto& n : u.nodes()) EXPECT_EQ(n->status(), NodeStatus::kIdle) << n->name();
  Tree v = make(
      R"(<Fallback><Step name="A" _skipIf="true"/><Step name="B" answers="FAILURE"/></Fallback>)");
  EXPECT_EQ(v.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"B:tick"}));
}

TEST_F(ControlsTest, HaltTreeHaltsRunningLeavesOnce) {
  Tree t = make(R"(<Sequence><Step name="A"/><Parallel><Worker name="W1" ticks="5"/>
                   <Worker name="W2" ticks="5"/></Parallel></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  rec.take();
  t.haltTree();
  EXPECT_EQ(rec.take(), (Log{"W1:halted", "W2:halted"}));
  for (const auto& n : t.nodes()) EXPECT_EQ(n->status(), NodeStatus::kIdle) << n->name();
  t.haltTree();  // nothing is running any more: no second onHalted
  EXPECT_TRUE(rec.take().empty());
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

TEST_F(ControlsTest, SwitchTicksTheMatchingCaseAndHaltsThePreviousOne) {
  factory->registerScriptingEnum("BLUE", 7);
  bb->set("v", "b");
  Tree t = make(R"(<Switch3 variable="{v}" case_1="a" case_2="b" case_3="BLUE">
      <Step name="A"/><Worker name="B" ticks="5"/><Step name="Blue"/><Step name="Default"/></Switch3>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  bb->set("v", "7");  // the number of the enum BLUE
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  bb->set("v", "zzz");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"B:start", "B:halted", "Blue:tick", "Default:tick"}));
  EXPECT_THROW(make(R"(<Switch2 variable="x" case_1="a" case_2="b"><Step/></Switch2>)").tickOnce(),
               BtError);
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

TEST_F(ControlsTest, ParallelThresholdFromTheBlackboardIsReadAtEveryTick) {
  bb->set("n", 1);
  Tree t = make(R"(<Parallel success_count="{n}"><Step name="A"/><Step name="B"/></Parallel>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
  bb->set("n", 2);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "B:tick"}));
}

}  // namespace
}  // namespace evb::bt
