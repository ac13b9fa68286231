// Leaves, stateful actions and the pre/post conditions of every node.
#include <gtest/gtest.h>

#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

using testing::doc;
using testing::Recorder;
using Log = std::vector<std::string>;

class LeavesTest : public ::testing::Test {
 protected:
  Tree make(const std::string& body) { return factory->createTreeFromText(doc(body), bb); }
  Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
  Blackboard::Ptr bb = Blackboard::create();
};

TEST_F(LeavesTest, AlwaysSuccessAndAlwaysFailure) {
  EXPECT_EQ(make("<AlwaysSuccess/>").tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(make("<AlwaysFailure/>").tickOnce(), NodeStatus::kFailure);
}

TEST_F(LeavesTest, ScriptAssignsAndScriptConditionTests) {
  Tree t = make(R"(<Sequence><Script code="a := 3; b := a * 2 + 1; s := 'x' .. 'y'"/>
                   <ScriptCondition code="b == 7 &amp;&amp; s == 'xy'"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(bb->get<int>("a"), 3);
  EXPECT_DOUBLE_EQ(*bb->get<double>("b"), 7.0);
  EXPECT_EQ(bb->get<std::string>("s"), "xy");
  EXPECT_EQ(make(R"(<ScriptCondition code="b &lt; 7"/>)").tickOnce(), NodeStatus::kFailure);
}

TEST_F(LeavesTest, SetBlackboardWritesTextOrCopiesAnEntry) {
  Tree t = make(R"(<Sequence><SetBlackboard value="42" output_key="k"/>
                   <SetBlackboard value="{k}" output_key="k2"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(bb->get<std::string>("k"), "42");
  EXPECT_EQ(bb->get<int>("k2"), 42);  // a text converts when read as a number
}

TEST_F(LeavesTest, UnsetBlackboardClearsTheEntry) {
  bb->set("k", 5);
  Tree t =
      make(R"(<Sequence><UnsetBlackboard key="k"/><ScriptCondition code="k == 5"/></Sequence>)");
  EXPECT_THROW(t.tickOnce(), BtError);  // reading an unset entry is an error
  EXPECT_FALSE(bb->get<int>("k").has_value());
}

TEST_F(LeavesTest, FailureIfAndSuccessIfReplaceTheTick) {
  bb->set("x", 1);
  EXPECT_EQ(make(R"(<Step name="A" _failureIf="x == 1"/>)").tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(make(R"(<Step name="B" answers="FAILURE" _successIf="x == 1"/>)").tickOnce(),
            NodeStatus::kSuccess);
  EXPECT_EQ(make(R"(<Step name="C" _failureIf="x == 2"/>)").tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"C:tick"}));
}

TEST_F(LeavesTest, WhileConditionSkipsAndHaltsARunningNode) {
  bb->set("go", false);
  Tree idle = make(R"(<Worker name="V" ticks="5" _while="go"/>)");
  EXPECT_EQ(idle.tickOnce(), NodeStatus::kSkipped);
  bb->set("go", true);
  Tree t = make(R"(<Worker name="W" ticks="5" _while="go"/>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  bb->set("go", false);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSkipped);
  EXPECT_EQ(rec.take(), (Log{"W:start", "W:halted"}));
  EXPECT_EQ(t.rootNode()->status(), NodeStatus::kIdle);
}

TEST_F(LeavesTest, PostConditionsRunOnTheMatchingOutcome) {
  Tree t = make(R"(<Sequence><Step _onSuccess="r := 'ok'" _post="n := 7"/>
                   <Step answers="FAILURE" _onFailure="f := 1" _onSuccess="never := 1" _post="n += 1"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(bb->get<std::string>("r"), "ok");
  EXPECT_EQ(bb->get<int>("f"), 1);
  EXPECT_EQ(bb->get<int>("n"), 8);
  EXPECT_EQ(bb->getEntry("never"), nullptr);
}

TEST_F(LeavesTest, OnHaltedRunsOnlyWhenARunningNodeIsHalted) {
  bb->set("h", 0);
  Tree t = make(R"(<Sequence><Worker name="W" ticks="5" _onHalted="h += 1"/></Sequence>)");
  t.haltTree();
  EXPECT_EQ(bb->get<int>("h"), 0);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  t.haltTree();
  EXPECT_EQ(bb->get<int>("h"), 1);
  EXPECT_EQ(rec.take(), (Log{"W:start", "W:halted"}));
}

TEST_F(LeavesTest, StatefulActionStartsRunsAndIsHaltedOnce) {
  Tree t = make(R"(<ReactiveSequence><Step name="C" answers="SUCCESS;SUCCESS;FAILURE"/>
                   <Worker name="W" ticks="3"/></ReactiveSequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  EXPECT_EQ(rec.take(), (Log{"C:tick", "W:start", "C:tick", "W:running", "C:tick", "W:halted"}));
  t.haltTree();
  EXPECT_TRUE(rec.take().empty());
}

TEST_F(LeavesTest, SleepRunsForTreeTime) {
  Tree t = make(R"(<Sleep msec="50"/>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.nextDeadlineNs(), 50'000'000);
  t.setTime(0.049);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  t.setTime(0.05);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
}

TEST_F(LeavesTest, SimpleActionRegisteredFromAFunction) {
  int calls = 0;
  factory->registerSimpleAction("Count",
                                [&calls](TreeNode& node) {
                                  ++calls;
                                  return node.setOutput("out", calls) ? NodeStatus::kSuccess
                                                                      : NodeStatus::kFailure;
                                },
                                {OutputPort<int>("out")});
  Tree t = make(R"(<Count out="{c}"/>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(bb->get<int>("c"), 2);
}

}  // namespace
}  // namespace evb::bt
