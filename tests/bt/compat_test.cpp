// Scenarios whose outcome BehaviorTree.CPP 4.x documents in its own test-suite (same trees, same
// expected statuses and blackboard values), checked against this engine.
#include <gtest/gtest.h>

#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

using testing::Recorder;
using Log = std::vector<std::string>;

// A stateful action that stays RUNNING until halted.
class ForeverRunning : public StatefulActionNode {
 public:
  using StatefulActionNode::StatefulActionNode;

 protected:
  NodeStatus onStart() override { return NodeStatus::kRunning; }
  NodeStatus onRunning() override { return NodeStatus::kRunning; }
  void onHalted() override {}
};

class CompatTest : public ::testing::Test {
 protected:
  void SetUp() override { factory->registerNodeType<ForeverRunning>("ForeverRunning"); }
  Tree make(const std::string& xml) { return factory->createTreeFromText(xml); }
  Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
};

TEST_F(CompatTest, PostConditionsCountEveryRetry) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
      <Script code="x := 0; y := 0"/>
      <RetryUntilSuccessful num_attempts="4">
        <AlwaysFailure _onFailure="x += 1" _post="y += 2"/>
      </RetryUntilSuccessful></Sequence></BehaviorTree></root>)");
  EXPECT_EQ(t.tickWhileRunning(), NodeStatus::kFailure);
  EXPECT_EQ(t.rootBlackboard()->get<int>("x"), 4);
  EXPECT_EQ(t.rootBlackboard()->get<int>("y"), 8);
}

TEST_F(CompatTest, HaltedByParallelRunsOnHaltedNotPost) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
      <Script code="state := 'begin'"/>
      <Parallel success_count="-1" failure_count="1">
        <Sleep msec="500" _onHalted="state = 'halted'" _post="state = 'post'"/>
        <AlwaysFailure/>
      </Parallel></Sequence></BehaviorTree></root>)");
  EXPECT_EQ(t.tickWhileRunning(), NodeStatus::kFailure);
  EXPECT_EQ(t.rootBlackboard()->get<std::string>("state"), "halted");
}

TEST_F(CompatTest, PreconditionsCompareNumbersAndStrings) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
      <Script code="a := 1.1; b := (1.0 + 0.1); s := 'world'; u := 'world'"/>
      <Precondition if="a == b" else="FAILURE"><Step name="A"/></Precondition>
      <Precondition if="a == 2" else="SUCCESS"><Step name="B"/></Precondition>
      <Precondition if="s == u" else="FAILURE"><Step name="C"/></Precondition>
      </Sequence></BehaviorTree></root>)");
  EXPECT_EQ(t.tickWhileRunning(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"A:tick", "C:tick"}));
}

TEST_F(CompatTest, SkipIfIsIgnoredWhileRunning) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree>
      <ForeverRunning _skipIf="check == false"/></BehaviorTree></root>)");
  t.rootBlackboard()->set("check", false);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSkipped);
  t.rootBlackboard()->set("check", true);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  t.rootBlackboard()->set("check", false);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
}

TEST_F(CompatTest, WhileFalseHaltsAndRunsOnHalted) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
      <ForeverRunning _while="a == 1" _onHalted="b = 69"/></Sequence></BehaviorTree></root>)");
  t.rootBlackboard()->set("a", 1);
  t.rootBlackboard()->set("b", 0);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(t.rootBlackboard()->get<int>("b"), 0);
  t.rootBlackboard()->set("a", 0);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSkipped);
  EXPECT_EQ(t.rootBlackboard()->get<int>("b"), 69);
}

TEST_F(CompatTest, SkippedSequenceRecoversWhenNoLongerSkipped) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
      <AlwaysSuccess _skipIf="skip"/></Sequence></BehaviorTree></root>)");
  for (int i = 0; i < 2; ++i) {
    t.rootBlackboard()->set("skip", true);
    EXPECT_EQ(t.tickWhileRunning(), NodeStatus::kSkipped);
    t.rootBlackboard()->set("skip", false);
    EXPECT_EQ(t.tickWhileRunning(), NodeStatus::kSuccess);
  }
}

TEST_F(CompatTest, OnSuccessScriptsChainSkippedSiblings) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
      <Step name="A" _skipIf="v != 1"/>
      <Step name="B" _skipIf="v != 2" _onSuccess="v = 1"/>
      <Step name="C" _skipIf="v != 3" _onSuccess="v = 2"/></Sequence></BehaviorTree></root>)");
  t.rootBlackboard()->set("v", 3);
  t.tickOnce();
  EXPECT_EQ(rec.take(), (Log{"C:tick"}));
  t.tickOnce();
  EXPECT_EQ(rec.take(), (Log{"B:tick"}));
  t.tickOnce();
  EXPECT_EQ(rec.take(), (Log{"A:tick"}));
}

TEST_F(CompatTest, SkipIfOnSubTreesWithRemappedAndLiteralValues) {
  Tree t = make(R"(<root BTCPP_format="4" main_tree_to_execute="Main">
    <BehaviorTree ID="Main"><Sequence>
      <Script code="flag := true; other := false"/>
      <SubTree ID="Gate" param="{flag}"/>
      <SubTree ID="Gate" param="{other}"/>
      <SubTree ID="Gate" param="true"/>
    </Sequence></BehaviorTree>
    <BehaviorTree ID="Gate"><Sequence><SubTree ID="Body" _skipIf="param != true"/></Sequence></BehaviorTree>
    <BehaviorTree ID="Body"><Step name="Body"/></BehaviorTree></root>)");
  EXPECT_EQ(t.tickWhileRunning(), NodeStatus::kSuccess);
  EXPECT_EQ(rec.take(), (Log{"Body:tick", "Body:tick"}));
}

TEST_F(CompatTest, AnonymousSingleTreeLoads) {
  Tree t = make(R"(<root BTCPP_format="4"><BehaviorTree><AlwaysSuccess/></BehaviorTree></root>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
}

}  // namespace
}  // namespace evb::bt
