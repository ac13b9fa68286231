// Whole runs of the example trees on the simulated clock: final status, blackboard, visits.
#include <gtest/gtest.h>

#include "bt/factory.h"
#include "bt/tree.h"
#include "tests/bt/child_process.h"

namespace evb::bt {
namespace {

std::string example(const std::string& name) {
  return std::string(EVB_SOURCE_ROOT) + "/assets/trees/examples/" + name;
}

TEST(RunTest, RunDemoEndsLikeBehaviorTreeCpp) {
  Factory factory;
  Tree tree = factory.createTreeFromFile(example("run_demo.xml"));
  const Tree::RunResult r = tree.runToCompletion(1000);
  EXPECT_EQ(r.status, NodeStatus::kSuccess);
  EXPECT_EQ(r.root_ticks, 5);  // 3 delays, the timeout, and the first tick
  const Blackboard::Ptr bb = tree.rootBlackboard();
  EXPECT_EQ(bb->get<int>("count"), 3);
  EXPECT_EQ(bb->get<int>("total"), 6);
  EXPECT_EQ(bb->get<int>("timed_out"), 1);
  EXPECT_EQ(bb->get<std::string>("label"), "done");
  EXPECT_EQ(bb->getEntry("amount"), nullptr);  // the subtree's own keys stay in it
  EXPECT_NEAR(tree.timeS(), 0.35, 1e-12);      // 3 x 100 ms delays + the 50 ms timeout
}

TEST(RunTest, SortCyclePlacesEveryPart) {
  Factory factory;
  Tree tree = factory.createTreeFromFile(example("sort_cycle.xml"));
  const Tree::RunResult r = tree.runToCompletion(1000);
  EXPECT_EQ(r.status, NodeStatus::kSuccess);
  const Blackboard::Ptr bb = tree.rootBlackboard();
  EXPECT_EQ(bb->get<int>("placed"), 3);
  EXPECT_EQ(bb->get<int>("parts_left"), 0);
  EXPECT_EQ(bb->get<int>("failures"), 0);
  EXPECT_NEAR(tree.timeS(), 3 * (0.5 + 1.5), 1e-9);
}

TEST(RunTest, RunStopsAtTheTickLimit) {
  Factory factory;
  Tree tree = factory.createTreeFromText(
      R"(<root BTCPP_format="4"><BehaviorTree ID="M"><KeepRunningUntilFailure><AlwaysSuccess/></KeepRunningUntilFailure></BehaviorTree></root>)");
  const Tree::RunResult r = tree.runToCompletion(7);
  EXPECT_EQ(r.status, NodeStatus::kRunning);
  EXPECT_EQ(r.root_ticks, 7);
}

TEST(RunTest, EndlessInstantLoopDoesNotHangTickOnce) {
  Factory factory;
  Tree tree = factory.createTreeFromText(
      R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Repeat num_cycles="-1"><AlwaysSuccess/></Repeat></BehaviorTree></root>)");
  const std::uint64_t before = tree.context()->tick_count;
  EXPECT_EQ(tree.tickOnce(), NodeStatus::kRunning);
  EXPECT_EQ(tree.context()->tick_count - before, 2u * (Tree::kMaxWakeUpTicks + 1));
  EXPECT_EQ(tree.runToCompletion(3).root_ticks, 3);
}

// Hostile-input probe row 8: Repeat num_cycles=-1 over a synchronous child yields RUNNING after
// each cycle (as BehaviorTree.CPP 4.x's RepeatNode) and tickOnce re-ticks it 100,000 times, so
// `tree run --max-ticks N` did N x 100,000 root ticks: it never ended with the default N.
// A run also stops after max_node_ticks node ticks, and says so.
TEST(RunTest, NodeTickLimitEndsAnEndlessInstantLoop) {
  const char* xml =
      R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Repeat num_cycles="-1"><AlwaysSuccess/></Repeat></BehaviorTree></root>)";
  const testing::ChildOutcome outcome = testing::runInChild(
      [xml] {
        Factory factory;
        Tree tree = factory.createTreeFromText(xml);
        const Tree::RunResult r = tree.runToCompletion(100000, 1000000);
        return r.status == NodeStatus::kRunning && r.node_tick_limit_reached;
      },
      30);
  ASSERT_TRUE(outcome.exited && outcome.code == 0) << outcome.describe();

  Factory factory;
  Tree tree = factory.createTreeFromText(xml);
  const Tree::RunResult r = tree.runToCompletion(1000000000L, 1000000);
  EXPECT_EQ(r.status, NodeStatus::kRunning);
  EXPECT_TRUE(r.node_tick_limit_reached);
  EXPECT_EQ(r.node_ticks, 1000000u);  // 2 node ticks a cycle: the limit is hit exactly
  EXPECT_EQ(r.root_ticks, 5);         // 5 x (1 + 99,999 wake-up re-ticks) x 2 node ticks
  EXPECT_EQ(Tree::kDefaultMaxNodeTicks, 10000000u);
}

TEST(RunTest, NodeTickLimitDoesNotChangeFiniteRuns) {
  Factory factory;
  Tree tree = factory.createTreeFromFile(example("run_demo.xml"));
  const Tree::RunResult r = tree.runToCompletion(1000, Tree::kDefaultMaxNodeTicks);
  EXPECT_EQ(r.status, NodeStatus::kSuccess);
  EXPECT_EQ(r.root_ticks, 5);
  EXPECT_FALSE(r.node_tick_limit_reached);
  EXPECT_GT(r.node_ticks, 5u);
  // The root-tick limit is not the node-tick limit.
  Tree endless = factory.createTreeFromText(
      R"(<root BTCPP_format="4"><BehaviorTree ID="M"><KeepRunningUntilFailure><AlwaysSuccess/></KeepRunningUntilFailure></BehaviorTree></root>)");
  const Tree::RunResult e = endless.runToCompletion(7, Tree::kDefaultMaxNodeTicks);
  EXPECT_EQ(e.root_ticks, 7);
  EXPECT_FALSE(e.node_tick_limit_reached);
}

TEST(RunTest, BenchTreeVisitsEveryNodeEachRootTick) {
  Factory factory;
  Tree tree = factory.createTreeFromFile(example("bench_1000.xml"));
  ASSERT_EQ(tree.nodes().size(), 1000u);
  for (int i = 0; i < 3; ++i) {
    const std::uint64_t before = tree.context()->tick_count;
    EXPECT_EQ(tree.tickExactlyOnce(), NodeStatus::kSuccess);
    EXPECT_EQ(tree.context()->tick_count - before, 1000u);
  }
  for (const auto& node : tree.nodes()) EXPECT_EQ(node->status(), NodeStatus::kIdle);
}

}  // namespace
}  // namespace evb::bt
