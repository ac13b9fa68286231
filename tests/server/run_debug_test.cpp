// Debugging a live `mini` run's tree: a breakpoint on Grasp pauses the run when a Grasp starts
// (the world stands still), the node's ports show the part it grasps, a step stops at the next
// node; a broken tree posted meanwhile is refused with its line and changes nothing, a tree with
// the collection order reversed takes over after the part in hand and the next part follows it;
// the report says which tree released which part.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "bt/error.h"
#include "server/mission/groot2_publisher.h"
#include "server/mission/run.h"
#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

std::shared_ptr<const RunSnapshot> waitFor(const Run& run,
                                           const std::function<bool(const RunSnapshot&)>& done,
                                           std::chrono::seconds limit = std::chrono::seconds(180)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    std::shared_ptr<const RunSnapshot> snapshot = run.snapshot();
    if (snapshot && done(*snapshot)) return snapshot;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return nullptr;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The shipped tree with its four class subtrees in the opposite order.
std::string reversedOrderTree(const std::string& xml) {
  const std::regex subtree(R"(      <SubTree [^>]*/>\n)");
  std::vector<std::string> subtrees;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), subtree);
       it != std::sregex_iterator(); ++it) {
    subtrees.push_back(it->str());
  }
  std::string joined, reversed;
  for (const std::string& s : subtrees) joined += s;
  for (auto it = subtrees.rbegin(); it != subtrees.rend(); ++it) reversed += *it;
  const std::size_t at = xml.find(joined);
  if (subtrees.size() != 4 || at == std::string::npos) return "";
  return xml.substr(0, at) + reversed + xml.substr(at + joined.size());
}

// A `mini` run of seed 1, the robot alone.
RunConfig miniRobotAlone() {
  RunConfig config;
  config.scenario = "mini";
  config.seed = 1;
  config.operator_mode = OperatorMode::kNone;
  config.source_root = sourceRoot();
  return config;
}

TEST(RunDebug, BreakpointStepAndReloadOfTheCollectionOrder) {
  RunConfig config = miniRobotAlone();
  server::Run run("debug", config);
  const std::string shipped = readFile(sourceRoot() + "/assets/trees/sort_battery.xml");
  const std::string reversed = reversedOrderTree(shipped);
  ASSERT_FALSE(reversed.empty()) << "the shipped tree no longer has four SubTree lines";

  // Which class subtree starts after the reload took over.
  std::mutex mutex;
  bool reloaded = false;
  std::vector<std::string> subtrees_started_after_reload;
  run.addEventListener([&](const RunEvent& event) {
    const nlohmann::json data = nlohmann::json::parse(event.json);
    std::lock_guard lock(mutex);
    if (event.type == "tree" && data.value("status", "") == "active") reloaded = true;
    if (event.type == "status" && reloaded && data.value("id", "") == "SubTree" &&
        data.value("prev", "") == "IDLE") {
      subtrees_started_after_reload.push_back(data.value("path", ""));
    }
  });

  EXPECT_THROW(run.addBreakpoint("NoSuchNode"), UnknownNodeError);
  const std::vector<BreakpointNode> set = run.addBreakpoint("Grasp");
  ASSERT_EQ(set.size(), 4u) << "one Grasp per class subtree";
  run.start();

  std::shared_ptr<const RunSnapshot> paused = waitFor(run, [](const RunSnapshot& s) {
    return s.status == RunStatus::kPaused || s.status == RunStatus::kFinished;
  });
  ASSERT_TRUE(paused);
  ASSERT_EQ(paused->status, RunStatus::kPaused);
  ASSERT_TRUE(paused->breakpoint_hit);
  EXPECT_EQ(paused->breakpoint_hit->node.type, "Grasp");
  EXPECT_FALSE(paused->breakpoint_hit->by_step);
  EXPECT_NE(paused->breakpoint_hit->node.path.find("collect_cover_plate_a"), std::string::npos);
  EXPECT_EQ(paused->parts_placed, 0);
  // Paused: the world does not move.
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_EQ(run.snapshot()->sim_time_s, paused->sim_time_s);

  const NodeDetails grasp = run.nodeDetails(paused->breakpoint_hit->node.uid);
  EXPECT_TRUE(grasp.breakpoint);
  EXPECT_EQ(grasp.status, "RUNNING");
  bool object_port = false;
  for (const NodePort& port : grasp.ports) {
    if (port.name != "object_id") continue;
    object_port = true;
    EXPECT_EQ(port.written, "{object_id}");
    EXPECT_EQ(port.value, "cover_plate_a");
  }
  EXPECT_TRUE(object_port);
  EXPECT_THROW(run.nodeDetails(10000), UnknownNodeError);

  // A broken tree: refused with its line, the run keeps its tree.
  try {
    run.reloadTree(
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"X\">\n    <Sequence>\n"
        "  </BehaviorTree>\n</root>\n");
    ADD_FAILURE() << "a broken tree was accepted";
  } catch (const bt::BtError& error) {
    ASSERT_FALSE(error.diagnostics().empty());
    EXPECT_GT(error.diagnostics()[0].line, 0) << error.what();
  }
  EXPECT_EQ(run.treeVersions().size(), 1u);
  EXPECT_EQ(run.reloadTree(reversed), 2);

  run.step();
  std::shared_ptr<const RunSnapshot> stepped = waitFor(run, [&](const RunSnapshot& s) {
    return s.status == RunStatus::kPaused && s.breakpoint_hit && s.breakpoint_hit->by_step;
  });
  ASSERT_TRUE(stepped);
  EXPECT_GE(stepped->sim_time_s, paused->sim_time_s);
  EXPECT_NE(stepped->breakpoint_hit->node.uid, paused->breakpoint_hit->node.uid);
  EXPECT_EQ(stepped->tree_version, 1);
  EXPECT_EQ(stepped->tree_version_pending, std::optional<int>(2));

  run.clearBreakpoints();
  EXPECT_TRUE(run.breakpoints().empty());
  run.resume();
  ASSERT_TRUE(waitFor(run, [](const RunSnapshot& s) {
    return s.status != RunStatus::kRunning && s.status != RunStatus::kPaused &&
           s.status != RunStatus::kCreated;
  }));
  run.wait();
  EXPECT_EQ(run.snapshot()->status, RunStatus::kFinished);
  EXPECT_THROW(run.reloadTree(reversed), RunStateError);

  // The reversed order took over after plate A: the bracket's subtree ran next.
  {
    std::lock_guard lock(mutex);
    ASSERT_FALSE(subtrees_started_after_reload.empty());
    EXPECT_EQ(subtrees_started_after_reload[0], "collect_l_bracket");
  }
  const TrialResult result = run.trialResult();
  ASSERT_EQ(result.tree_versions.size(), 2u);
  EXPECT_EQ(result.tree_versions[1].source, "posted");
  EXPECT_GT(result.tree_versions[1].from_sim_time_s, paused->sim_time_s);
  for (const PartResult& part : result.parts) {
    EXPECT_EQ(part.outcome, "placed") << part.id;
    EXPECT_EQ(part.tree_version, part.part_class == "cover_plate_a" ? 1 : 2) << part.id;
  }
  const nlohmann::json report = nlohmann::json::parse(run.reportJson());
  EXPECT_EQ(report["trials"][0]["tree_versions"].size(), 2u);
}

// Groot2 sets a breakpoint hook on the first Grasp of a live run: the run pauses there as with
// its own breakpoints, Groot2 hears of it on the PUB socket, and its unlock resumes the run.
TEST(RunDebug, AGroot2BreakpointHookPausesTheRunAndItsUnlockResumesIt) {
  RunConfig config = miniRobotAlone();
  std::unique_ptr<server::Run> run;
  for (int attempt = 0; attempt < 50 && !run; ++attempt) {
    config.groot2_port = 24000 + 2 * ((getpid() * 11 + attempt * 97) % 8000);
    try {
      run = std::make_unique<server::Run>("groot2", config);
    } catch (const mission::Groot2PortError&) {
    }
  }
  ASSERT_TRUE(run) << "no free pair of ports";
  const std::shared_ptr<const RunSnapshot> created = run->snapshot();
  int grasp = 0;
  for (const TreeNodeView& node : created->tree) {
    if (node.type == "Grasp" && grasp == 0) grasp = node.uid;
  }
  ASSERT_GT(grasp, 0);

  zmq::context_t context;
  zmq::socket_t requests(context, zmq::socket_type::req);
  zmq::socket_t notices(context, zmq::socket_type::sub);
  for (zmq::socket_t* socket : {&requests, &notices}) {
    socket->set(zmq::sockopt::linger, 0);
    socket->set(zmq::sockopt::rcvtimeo, 5000);
  }
  notices.set(zmq::sockopt::subscribe, "");
  requests.connect("tcp://127.0.0.1:" + std::to_string(*config.groot2_port));
  notices.connect("tcp://127.0.0.1:" + std::to_string(*config.groot2_port + 1));
  // Groot2's request: 6 header bytes (protocol 2, type, id), then the hook's JSON.
  const auto ask = [&](char type, const std::string& body) {
    std::vector<zmq::message_t> message;
    message.emplace_back(std::string{'\x02', type, '\x01', '\0', '\0', '\0'});
    message.emplace_back(body);
    zmq::send_multipart(requests, message);
    std::vector<zmq::message_t> reply;
    EXPECT_TRUE(zmq::recv_multipart(requests, std::back_inserter(reply)));
    return reply;
  };
  std::vector<zmq::message_t> reply = ask(
      'I', R"({"uid":)" + std::to_string(grasp) +
               R"(,"position":0,"mode":0,"once":true,"enabled":true,"desired_status":"SKIPPED"})");
  ASSERT_EQ(reply.size(), 1u) << (reply.size() > 1 ? reply[1].to_string() : "");
  ASSERT_EQ(run->breakpoints().size(), 1u);
  run->start();

  std::shared_ptr<const RunSnapshot> paused = waitFor(*run, [](const RunSnapshot& s) {
    return s.status == RunStatus::kPaused || s.status == RunStatus::kFinished;
  });
  ASSERT_TRUE(paused);
  ASSERT_EQ(paused->status, RunStatus::kPaused);
  ASSERT_TRUE(paused->breakpoint_hit);
  EXPECT_EQ(paused->breakpoint_hit->node.uid, grasp);
  std::vector<zmq::message_t> notice;
  ASSERT_TRUE(zmq::recv_multipart(notices, std::back_inserter(notice)));
  ASSERT_EQ(notice.size(), 2u);
  EXPECT_EQ(notice[0].data<char>()[1], 'N');
  EXPECT_EQ(notice[1].to_string(), std::to_string(grasp));

  // Unlock: the run goes on, and the once-only hook is gone.
  reply = ask('U', R"({"uid":)" + std::to_string(grasp) +
                       R"(,"position":0,"desired_status":"SKIPPED","remove_when_done":false})");
  ASSERT_EQ(reply.size(), 1u);
  EXPECT_TRUE(waitFor(
      *run,
      [&](const RunSnapshot& s) {
        return s.status != RunStatus::kPaused && s.sim_time_s > paused->sim_time_s;
      },
      std::chrono::seconds(30)));
  EXPECT_TRUE(run->breakpoints().empty());
  run->stop();
  run->wait();
}

}  // namespace
}  // namespace evb::server::testing
