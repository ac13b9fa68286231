// Breakpoints on a tree of built-in nodes: a node with a breakpoint stops the tree when it
// starts (not while it keeps running), a step stops at the next node to start, nodes are named by
// uid, path, name or type, and a replaced tree keeps the breakpoints whose paths it still has.
#include "server/mission/tree_debugger.h"

#include <gtest/gtest.h>

#include "bt/factory.h"
#include "bt/tree.h"

namespace evb::mission {
namespace {

// uids depth first: 1 Sequence, 2 first, 3 Sub (SubTree), 4 Sleep, 5 last.
constexpr const char* kTreeXml = R"(
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <AlwaysSuccess name="first"/>
      <SubTree ID="Wait" name="wait"/>
      <AlwaysSuccess name="last"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Wait">
    <Sleep name="nap" msec="1000"/>
  </BehaviorTree>
</root>)";

class TreeDebuggerTest : public testing::Test {
 protected:
  TreeDebuggerTest() : tree_(factory_.createTreeFromText(kTreeXml)) {
    tree_.addObserver(&debugger_);
  }
  ~TreeDebuggerTest() override { tree_.removeObserver(&debugger_); }

  bt::NodeStatus tickAt(double time_s) {
    tree_.setTime(time_s);
    return tree_.tickExactlyOnce();
  }

  bt::Factory factory_;
  bt::Tree tree_;
  TreeDebugger debugger_;
};

TEST_F(TreeDebuggerTest, NodesAreFoundByUidPathNameOrType) {
  EXPECT_EQ(TreeDebugger::find(tree_, "4").at(0).name, "nap");
  const std::vector<BreakpointNode> by_name = TreeDebugger::find(tree_, "nap");
  ASSERT_EQ(by_name.size(), 1u);
  EXPECT_EQ(by_name[0].uid, 4);
  EXPECT_EQ(by_name[0].type, "Sleep");
  EXPECT_EQ(TreeDebugger::find(tree_, by_name[0].path).at(0).uid, 4);
  // A type names every node of that type.
  const std::vector<BreakpointNode> successes = TreeDebugger::find(tree_, "AlwaysSuccess");
  ASSERT_EQ(successes.size(), 2u);
  EXPECT_EQ(successes[0].name, "first");
  EXPECT_EQ(successes[1].name, "last");
  EXPECT_TRUE(TreeDebugger::find(tree_, "nothing").empty());
  EXPECT_TRUE(TreeDebugger::find(tree_, "99").empty());
}

TEST_F(TreeDebuggerTest, ABreakpointStopsWhenItsNodeStartsAndNotWhileItRuns) {
  debugger_.add(TreeDebugger::find(tree_, "nap"));
  EXPECT_TRUE(debugger_.has(4));
  ASSERT_EQ(tickAt(0.0), bt::NodeStatus::kRunning);
  std::optional<BreakpointHit> hit = debugger_.takeHit();
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->node.uid, 4);
  EXPECT_FALSE(hit->by_step);
  EXPECT_FALSE(debugger_.takeHit()) << "one hit is taken once";
  // Still sleeping: no new start, no stop.
  ASSERT_EQ(tickAt(0.5), bt::NodeStatus::kRunning);
  EXPECT_FALSE(debugger_.takeHit());
  ASSERT_EQ(tickAt(1.5), bt::NodeStatus::kSuccess);
  EXPECT_FALSE(debugger_.takeHit());
  // The next round starts the Sleep again: it stops again, at the time it started.
  ASSERT_EQ(tickAt(2.0), bt::NodeStatus::kRunning);
  hit = debugger_.takeHit();
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->sim_time_s, 2.0);
}

TEST_F(TreeDebuggerTest, AStepStopsAtTheNextNodeToStart) {
  debugger_.stepToNextNode();
  ASSERT_EQ(tickAt(0.0), bt::NodeStatus::kRunning);
  std::optional<BreakpointHit> hit = debugger_.takeHit();
  ASSERT_TRUE(hit);
  EXPECT_TRUE(hit->by_step);
  EXPECT_EQ(hit->node.uid, 1) << "the root starts first";
  // The step is used up: nothing else stops the tree.
  ASSERT_EQ(tickAt(1.5), bt::NodeStatus::kSuccess);
  EXPECT_FALSE(debugger_.takeHit());
  // A step while a node runs stops at the next one to start after it: "last".
  ASSERT_EQ(tickAt(2.0), bt::NodeStatus::kRunning);
  debugger_.stepToNextNode();
  ASSERT_EQ(tickAt(3.5), bt::NodeStatus::kSuccess);
  hit = debugger_.takeHit();
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->node.name, "last");
}

TEST_F(TreeDebuggerTest, RemovedBreakpointsNoLongerStop) {
  debugger_.add(TreeDebugger::find(tree_, "AlwaysSuccess"));
  EXPECT_EQ(debugger_.breakpoints().size(), 2u);
  EXPECT_EQ(debugger_.remove(TreeDebugger::find(tree_, "first")), 1);
  EXPECT_EQ(debugger_.remove(TreeDebugger::find(tree_, "first")), 0);
  ASSERT_EQ(tickAt(0.0), bt::NodeStatus::kRunning);
  EXPECT_FALSE(debugger_.takeHit()) << "'first' ran without stopping";
  ASSERT_EQ(tickAt(1.5), bt::NodeStatus::kSuccess);
  const std::optional<BreakpointHit> hit = debugger_.takeHit();
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->node.name, "last");
  debugger_.clear();
  EXPECT_TRUE(debugger_.breakpoints().empty());
}

TEST_F(TreeDebuggerTest, AReplacedTreeKeepsTheBreakpointsWhosePathsItHas) {
  debugger_.add(TreeDebugger::find(tree_, "nap"));
  debugger_.add(TreeDebugger::find(tree_, "last"));
  // The same subtree, another node before it: "nap" has a new uid but the same path; "last" is
  // gone.
  bt::Tree other = factory_.createTreeFromText(R"(
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <AlwaysSuccess name="first"/>
      <AlwaysSuccess name="second"/>
      <SubTree ID="Wait" name="wait"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Wait">
    <Sleep name="nap" msec="1000"/>
  </BehaviorTree>
</root>)");
  const std::vector<std::string> dropped = debugger_.retarget(other);
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_NE(dropped[0].find("last"), std::string::npos) << dropped[0];
  ASSERT_EQ(debugger_.breakpoints().size(), 1u);
  EXPECT_EQ(debugger_.breakpoints()[0].uid, 5);
  EXPECT_TRUE(debugger_.has(5));
  EXPECT_FALSE(debugger_.has(4));
}

}  // namespace
}  // namespace evb::mission
