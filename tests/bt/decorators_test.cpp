// Decorators: status mapping, loops with wake-ups, the injected clock for Timeout and Delay.
#include <gtest/gtest.h>

#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

using testing::doc;
using testing::Recorder;
using Log = std::vector<std::string>;

class DecoratorsTest : public ::testing::Test {
 protected:
  Tree make(const std::string& body) { return factory->createTreeFromText(doc(body), bb); }
  Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
  Blackboard::Ptr bb = Blackboard::create();
};

TEST_F(DecoratorsTest, InverterSwapsCompletedStatusesOnly) {
  EXPECT_EQ(make(R"(<Inverter><Step/></Inverter>)").tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(make(R"(<Inverter><Step answers="FAILURE"/></Inverter>)").tickOnce(),
            NodeStatus::kSuccess);
  EXPECT_EQ(make(R"(<Inverter><Step answers="RUNNING"/></Inverter>)").tickOnce(),
            NodeStatus::kRunning);
}

TEST_F(DecoratorsTest, ForceSuccessAndForceFailure) {
  EXPECT_EQ(make(R"(<ForceSuccess><Step answers="FAILURE"/></ForceSuccess>)").tickOnce(),
            NodeStatus::kSuccess);
  EXPECT_EQ(make(R"(<ForceFailure><Step/></ForceFailure>)").tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(make(R"(<ForceFailure><Step answers="RUNNING"/></ForceFailure>)").tickOnce(),
            NodeStatus::kRunning);
}

TEST_F(DecoratorsTest, RepeatYieldsBetweenSynchronousCycles) {
  Tree t = make(R"(<Repeat num_cycles="3"><Step name="A"/></Repeat>)");
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "A:tick", "A:tick"}));
  // tickOnce follows the wake-ups: the three cycles in one call.
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take().size(), 3u);
}

TEST_F(DecoratorsTest, RepeatStopsAtFailureAndRestartsCounting) {
  Tree t =
      make(R"(<Repeat num_cycles="3"><Step name="A" answers="SUCCESS;FAILURE;SUCCESS"/></Repeat>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "A:tick"}));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take().size(), 3u);
}

TEST_F(DecoratorsTest, RepeatOfAsynchronousChildContinuesInTheSameTick) {
  Tree t = make(R"(<Repeat num_cycles="2"><Worker name="W" ticks="1"/></Repeat>)");
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"W:start"}));
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"W:running", "W:start"}));  // no yield: the child was RUNNING
  EXPECT_EQ(t.tickExactlyOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"W:running"}));
}

TEST_F(DecoratorsTest, RetryUntilSuccessfulRetriesUpToTheLimit) {
  Tree t = make(
      R"(<RetryUntilSuccessful num_attempts="3"><Step name="A" answers="FAILURE;FAILURE;SUCCESS"/></RetryUntilSuccessful>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "A:tick", "A:tick"}));
  Tree u = make(
      R"(<RetryUntilSuccessful num_attempts="2"><Step name="B" answers="FAILURE"/></RetryUntilSuccessful>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"B:tick", "B:tick"}));
}

TEST_F(DecoratorsTest, TimeoutHaltsTheChildOnTheTreeClock) {
  Tree t = make(R"(<Timeout msec="100"><Worker name="W" ticks="10"/></Timeout>)");
  t.setTime(0.0);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.nextDeadlineNs(), 100'000'000);
  t.setTime(0.099);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"W:start", "W:running"}));
  t.setTime(0.1);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"W:halted"}));
  EXPECT_EQ(t.nextDeadlineNs(), -1);
  // A fresh start measures from the new first tick.
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.nextDeadlineNs(), 200'000'000);
}

TEST_F(DecoratorsTest, TimeoutLetsAFastChildFinish) {
  Tree t = make(R"(<Timeout msec="100"><Worker name="W" ticks="1"/></Timeout>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  t.setTime(0.05);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
}

TEST_F(DecoratorsTest, DelayWaitsOnTheTreeClockBeforeTickingTheChild) {
  Tree t = make(R"(<Delay delay_msec="200"><Step name="A"/></Delay>)");
  t.setTime(1.0);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.nextDeadlineNs(), 1'200'000'000);
  t.setTime(1.1);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_TRUE(rec.take().empty());
  t.setTime(1.2);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
}

TEST_F(DecoratorsTest, ZeroDelayCompletesWithinOneTickOnce) {
  Tree t = make(R"(<Delay delay_msec="0"><Step name="A"/></Delay>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
}

TEST_F(DecoratorsTest, KeepRunningUntilFailure) {
  Tree t = make(
      R"(<KeepRunningUntilFailure><Step answers="SUCCESS;SUCCESS;FAILURE"/></KeepRunningUntilFailure>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
}

TEST_F(DecoratorsTest, RunOnceSkipsOrRepeatsTheFirstAnswer) {
  Tree t = make(R"(<RunOnce><Step name="A"/></RunOnce>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSkipped);
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
  Tree u =
      make(R"(<RunOnce then_skip="false"><Step name="B" answers="FAILURE;SUCCESS"/></RunOnce>)");
  EXPECT_EQ(u.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(u.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"B:tick"}));
}

TEST_F(DecoratorsTest, PreconditionChecksOnlyUntilTheChildRuns) {
  bb->set("x", 5);
  Tree t = make(
      R"(<Precondition if="x > 3" else="SKIPPED"><Worker name="W" ticks="2"/></Precondition>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  bb->set("x", 0);  // no longer true, but the child already runs
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSkipped);
  EXPECT_EQ(rec.take(), (Log{"W:start", "W:running", "W:running"}));
}

TEST_F(DecoratorsTest, HaltReachesTheLeafThroughDecorators) {
  Tree t = make(
      R"(<Inverter><Timeout msec="1000"><Delay delay_msec="0"><Worker name="W" ticks="9"/></Delay></Timeout></Inverter>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(rec.take(), (Log{"W:start"}));
  t.haltTree();
  EXPECT_EQ(rec.take(), (Log{"W:halted"}));
  for (const auto& n : t.nodes()) EXPECT_EQ(n->status(), NodeStatus::kIdle);
}

}  // namespace
}  // namespace evb::bt
