// Observers: every status change with uid, path and tree time; JSON lines; the live snapshot.
#include "bt/observer.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

struct Collector : StatusObserver {
  std::vector<StatusChange> changes;
  std::vector<std::string> paths;
  void onStatusChange(const StatusChange& c) override {
    changes.push_back(c);
    paths.emplace_back(c.path);
  }
};

class ObserverTest : public ::testing::Test {
 protected:
  testing::Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
};

TEST_F(ObserverTest, EveryChangeInOrderWithTreeTime) {
  Tree t = factory->createTreeFromText(testing::doc(R"(<Sequence><Step name="A"/></Sequence>)"));
  Collector c;
  t.addObserver(&c);
  t.setTime(2.5);
  t.tickOnce();
  // Sequence IDLE->RUNNING, A IDLE->SUCCESS, A SUCCESS->IDLE (reset), Sequence RUNNING->SUCCESS,
  // then the completed root is reset.
  ASSERT_EQ(c.changes.size(), 5u);
  const std::vector<std::pair<std::uint16_t, NodeStatus>> expected = {{1, NodeStatus::kRunning},
                                                                      {2, NodeStatus::kSuccess},
                                                                      {2, NodeStatus::kIdle},
                                                                      {1, NodeStatus::kSuccess},
                                                                      {1, NodeStatus::kIdle}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(c.changes[i].uid, expected[i].first) << i;
    EXPECT_EQ(c.changes[i].status, expected[i].second) << i;
    EXPECT_EQ(c.changes[i].time_ns, 2'500'000'000);
  }
  EXPECT_EQ(c.changes[3].previous, NodeStatus::kRunning);
  EXPECT_EQ(c.paths[1], "A");
  EXPECT_EQ(c.paths[0], "Sequence::1");
  t.removeObserver(&c);
  t.tickOnce();
  EXPECT_EQ(c.changes.size(), 5u);
}

TEST_F(ObserverTest, HaltNotifiesDeepestFirst) {
  Tree t = factory->createTreeFromText(testing::doc(
      R"(<Sequence name="S"><Inverter name="I"><Worker name="W" ticks="9"/></Inverter></Sequence>)"));
  t.tickOnce();
  Collector c;
  t.addObserver(&c);
  t.haltTree();
  ASSERT_EQ(c.paths.size(), 3u);
  EXPECT_EQ(c.paths, (std::vector<std::string>{"W", "I", "S"}));
  for (const StatusChange& s : c.changes) EXPECT_EQ(s.status, NodeStatus::kIdle);
}

TEST_F(ObserverTest, JsonLinesLoggerWritesOneObjectPerChange) {
  Tree t = factory->createTreeFromText(testing::doc(R"(<Inverter><AlwaysSuccess/></Inverter>)"));
  std::ostringstream out;
  JsonLinesLogger logger(out);
  t.addObserver(&logger);
  t.setTime(0.5);
  t.tickOnce();
  std::istringstream in(out.str());
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_DOUBLE_EQ(j.at("t").get<double>(), 0.5);
    EXPECT_TRUE(j.contains("uid") && j.contains("path") && j.contains("prev") &&
                j.contains("status"));
    ++lines;
  }
  EXPECT_EQ(lines, 5);
  EXPECT_NE(out.str().find(R"("id":"AlwaysSuccess")"), std::string::npos);
}

TEST_F(ObserverTest, SnapshotCountsFailuresAndTimePerSubtree) {
  const char* xml = R"(<root BTCPP_format="4" main_tree_to_execute="Main">
    <BehaviorTree ID="Main"><Sequence><SubTree ID="Work"/><AlwaysFailure/></Sequence></BehaviorTree>
    <BehaviorTree ID="Work"><Worker name="W" ticks="2"/></BehaviorTree></root>)";
  Tree t = factory->createTreeFromText(xml);
  SnapshotObserver snap(t);
  t.addObserver(&snap);
  t.setTime(0.0);
  t.tickOnce();
  t.setTime(1.0);
  t.tickOnce();
  EXPECT_EQ(snap.snapshot().activeLeaves(), (std::vector<std::uint16_t>{3}));  // the Worker
  t.setTime(3.0);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kFailure);
  const TreeSnapshot s = snap.snapshot();
  ASSERT_EQ(s.nodes.size(), 4u);
  EXPECT_EQ(s.nodes[1].id, "SubTree");
  EXPECT_EQ(s.nodes[2].name, "W");
  EXPECT_EQ(s.nodes[2].parent_uid, 2);
  EXPECT_DOUBLE_EQ(s.nodes[2].running_time_s, 3.0);
  EXPECT_EQ(s.nodes[3].failure_count, 1u);
  EXPECT_EQ(s.nodes[0].failure_count, 1u);
  ASSERT_EQ(s.subtrees.size(), 2u);
  EXPECT_EQ(s.subtrees[1].tree_id, "Work");
  EXPECT_DOUBLE_EQ(s.subtrees[1].running_time_s, 3.0);
  EXPECT_EQ(s.subtrees[0].failure_count, 2u);  // the Sequence and AlwaysFailure
  const auto j = nlohmann::json::parse(s.toJson());
  EXPECT_EQ(j.at("nodes").size(), 4u);
  EXPECT_TRUE(j.at("active").empty());
  EXPECT_EQ(j.at("nodes")[2].at("status"), "IDLE");
}

}  // namespace
}  // namespace evb::bt
