// The Groot2 publisher answers a ZeroMQ REQ client written here from the protocol's description
// (BehaviorTree.CPP 4.x, groot2_protocol.h): the tree with its uids, the packed statuses of a
// running tree, the error form for what it does not support, and a clear error for a taken port.
#include "server/mission/groot2_publisher.h"

#include <gtest/gtest.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "bt/factory.h"
#include "bt/tree.h"
#include "server/mission/tree_debugger.h"

namespace evb::mission {
namespace {

// uids as BehaviorTree.CPP numbers them: depth first, a SubTree before its body, from 1.
constexpr const char* kTreeXml = R"(
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="main_sequence">
      <AlwaysSuccess name="before"/>
      <SubTree ID="Wait" name="waiting"/>
      <AlwaysSuccess name="after"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Wait">
    <Sleep msec="1000"/>
  </BehaviorTree>
</root>)";

constexpr std::uint8_t kRunning = 1, kSuccess = 2, kIdleAfterSuccess = 12;

struct Reply {
  std::vector<std::string> parts;
};

// A Groot2 client: a REQ socket that sends the 6-byte header (protocol 2, request type, request
// id little-endian) and any further parts, and waits at most 2 s for the reply.
class Client {
 public:
  explicit Client(int port) : socket_(context_, zmq::socket_type::req) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::rcvtimeo, 2000);
    socket_.connect("tcp://127.0.0.1:" + std::to_string(port));
  }

  std::optional<Reply> request(char type, std::uint32_t id,
                               const std::vector<std::string>& extra = {}) {
    std::string header(6, '\0');
    header[0] = 2;
    header[1] = type;
    for (int i = 0; i < 4; ++i) header[2 + i] = static_cast<char>((id >> (8 * i)) & 0xff);
    std::vector<zmq::message_t> message;
    message.emplace_back(header.data(), header.size());
    for (const std::string& part : extra) message.emplace_back(part.data(), part.size());
    zmq::send_multipart(socket_, message);
    std::vector<zmq::message_t> received;
    if (!zmq::recv_multipart(socket_, std::back_inserter(received))) return std::nullopt;
    Reply reply;
    for (const zmq::message_t& part : received) reply.parts.push_back(part.to_string());
    return reply;
  }

 private:
  zmq::context_t context_;
  zmq::socket_t socket_;
};

class Groot2PublisherTest : public testing::Test {
 protected:
  Groot2PublisherTest() : tree_(factory_.createTreeFromText(kTreeXml)) {
    // A free pair of ports: the first one this process can bind (other tests may hold some).
    for (int attempt = 0; attempt < 100 && !publisher_; ++attempt) {
      const int port = 20000 + 2 * ((getpid() * 7 + attempt * 131) % 15000);
      try {
        publisher_ = std::make_unique<Groot2Publisher>(tree_, factory_, "127.0.0.1", port);
        port_ = port;
      } catch (const Groot2PortError&) {
      }
    }
    if (publisher_) tree_.addObserver(publisher_.get());
  }
  ~Groot2PublisherTest() override {
    if (publisher_) tree_.removeObserver(publisher_.get());
  }

  // The STATUS reply's buffer as uid -> wire status (3 bytes a node: uid LE, status).
  static std::map<int, int> decodeStatus(const std::string& buffer) {
    std::map<int, int> out;
    for (std::size_t at = 0; at + 3 <= buffer.size(); at += 3) {
      const int uid =
          static_cast<std::uint8_t>(buffer[at]) | static_cast<std::uint8_t>(buffer[at + 1]) << 8;
      out[uid] = static_cast<std::uint8_t>(buffer[at + 2]);
    }
    return out;
  }

  bt::Factory factory_;
  bt::Tree tree_;
  std::unique_ptr<Groot2Publisher> publisher_;
  int port_ = 0;
};

TEST_F(Groot2PublisherTest, FullTreeCarriesTheUidOfEveryNodeOnItsElement) {
  ASSERT_NE(publisher_, nullptr);
  Client client(port_);
  const std::optional<Reply> reply = client.request('T', 0x01020304u);
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 2u);
  // Reply header: protocol 2, the request's type and id, then the tree's 16-byte id.
  const std::string& header = reply->parts[0];
  ASSERT_EQ(header.size(), 22u);
  EXPECT_EQ(header[0], 2);
  EXPECT_EQ(header[1], 'T');
  EXPECT_EQ(header.substr(2, 4), std::string("\x04\x03\x02\x01", 4));

  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(reply->parts[1].c_str()), tinyxml2::XML_SUCCESS) << reply->parts[1];
  std::map<int, std::string> element_of_uid;
  std::vector<const tinyxml2::XMLElement*> stack = {doc.RootElement()};
  while (!stack.empty()) {
    const tinyxml2::XMLElement* el = stack.back();
    stack.pop_back();
    if (std::string(el->Name()) == "TreeNodesModel") continue;
    if (const char* uid = el->Attribute("_uid")) element_of_uid[std::stoi(uid)] = el->Name();
    for (auto* c = el->FirstChildElement(); c != nullptr; c = c->NextSiblingElement()) {
      stack.push_back(c);
    }
  }
  ASSERT_EQ(element_of_uid.size(), tree_.nodes().size());
  for (const auto& node : tree_.nodes()) {
    const std::string expected =
        node->kind() == bt::NodeKind::kSubTree ? "SubTree" : node->registrationId();
    EXPECT_EQ(element_of_uid[node->uid()], expected) << "uid " << node->uid();
  }
  EXPECT_EQ(element_of_uid[1], "Sequence");
  EXPECT_EQ(element_of_uid[3], "SubTree");
  EXPECT_EQ(element_of_uid[4], "Sleep");
}

TEST_F(Groot2PublisherTest, StatusDecodesToEveryNodesUidAndStatusWhileTheTreeRuns) {
  ASSERT_NE(publisher_, nullptr);
  Client client(port_);
  std::optional<Reply> reply = client.request('S', 7);
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 2u);
  EXPECT_EQ(reply->parts[1].size(), 3 * tree_.nodes().size());
  EXPECT_EQ(decodeStatus(reply->parts[1]),
            (std::map<int, int>{{1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}}));

  tree_.setTime(0.0);
  ASSERT_EQ(tree_.tickExactlyOnce(), bt::NodeStatus::kRunning);  // the Sleep runs for 1 s
  reply = client.request('S', 8);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->parts[0][1], 'S');
  EXPECT_EQ(
      decodeStatus(reply->parts[1]),
      (std::map<int, int>{{1, kRunning}, {2, kSuccess}, {3, kRunning}, {4, kRunning}, {5, 0}}));

  tree_.setTime(1.5);
  ASSERT_EQ(tree_.tickExactlyOnce(), bt::NodeStatus::kSuccess);
  reply = client.request('S', 9);
  ASSERT_TRUE(reply);
  const std::map<int, int> done = decodeStatus(reply->parts[1]);
  // The sequence reset its children: IDLE is sent as 10 + the status they left.
  for (int uid = 2; uid <= 5; ++uid) EXPECT_EQ(done.at(uid), kIdleAfterSuccess) << "uid " << uid;
  for (const auto& node : tree_.nodes()) {
    const int expected = node->status() == bt::NodeStatus::kIdle ? done.at(node->uid())
                                                                 : static_cast<int>(node->status());
    EXPECT_EQ(done.at(node->uid()), expected) << "uid " << node->uid();
  }
}

TEST_F(Groot2PublisherTest, AReloadedTreeIsServedUnderANewTreeId) {
  ASSERT_NE(publisher_, nullptr);
  Client client(port_);
  std::optional<Reply> before = client.request('T', 1);
  ASSERT_TRUE(before);
  bt::Tree other = factory_.createTreeFromText(R"(
<root BTCPP_format="4">
  <BehaviorTree ID="Other">
    <Fallback name="other_fallback">
      <AlwaysFailure/>
      <AlwaysSuccess/>
      <AlwaysSuccess/>
    </Fallback>
  </BehaviorTree>
</root>)");
  tree_.removeObserver(publisher_.get());
  publisher_->setTree(other, factory_);
  other.addObserver(publisher_.get());

  std::optional<Reply> after = client.request('T', 2);
  ASSERT_TRUE(after);
  ASSERT_EQ(after->parts.size(), 2u);
  // Groot2 notices a new tree by its id in every reply's header.
  EXPECT_NE(after->parts[0].substr(6), before->parts[0].substr(6));
  EXPECT_NE(after->parts[1].find("other_fallback"), std::string::npos) << after->parts[1];
  EXPECT_EQ(after->parts[1].find("main_sequence"), std::string::npos);

  other.setTime(0.0);
  ASSERT_EQ(other.tickExactlyOnce(), bt::NodeStatus::kSuccess);
  std::optional<Reply> status = client.request('S', 3);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->parts[0].substr(6), after->parts[0].substr(6));
  // Four nodes; the fallback reset them: IDLE after FAILURE, SUCCESS, and the third never ran.
  EXPECT_EQ(decodeStatus(status->parts[1]),
            (std::map<int, int>{{1, kIdleAfterSuccess}, {2, 13}, {3, kIdleAfterSuccess}, {4, 0}}));
  other.removeObserver(publisher_.get());
  tree_.addObserver(publisher_.get());  // the fixture removes it from tree_
}

// Groot2's breakpoint hooks become the run's breakpoints: here a TreeDebugger on the fixture's tree
// stands where the run's is, and the test plays the run's part of calling breakpointReached.
TEST_F(Groot2PublisherTest, BreakpointHooksAreTheRunsBreakpointsAndTheirStopIsPublished) {
  ASSERT_NE(publisher_, nullptr);
  TreeDebugger debugger;
  std::vector<std::uint16_t> resumed;
  Groot2Breakpoints hooks;
  hooks.add = [&](std::uint16_t uid) {
    const std::vector<BreakpointNode> found = TreeDebugger::find(tree_, std::to_string(uid));
    debugger.add(found);
    return !found.empty();
  };
  hooks.remove = [&](std::uint16_t uid) { return debugger.remove({{uid, {}, {}, {}}}) > 0; };
  hooks.clear = [&] { debugger.clear(); };
  hooks.resume = [&](std::uint16_t uid) { resumed.push_back(uid); };
  hooks.list = [&] {
    std::vector<std::uint16_t> uids;
    for (const BreakpointNode& node : debugger.breakpoints()) uids.push_back(node.uid);
    return uids;
  };
  publisher_->setBreakpoints(hooks);
  tree_.addObserver(&debugger);
  Client client(port_);

  // A breakpoint before the Sleep's tick (uid 4): the reply is the header alone.
  std::optional<Reply> reply =
      client.request('I', 1, {R"({"uid":4,"position":0,"mode":0,"once":false,"enabled":true,
                   "desired_status":"SKIPPED"})"});
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 1u) << reply->parts[0];
  EXPECT_EQ(reply->parts[0][1], 'I');
  EXPECT_TRUE(debugger.has(4));
  reply = client.request('D', 2);
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 2u);
  const auto dump = nlohmann::json::parse(reply->parts[1]);
  ASSERT_EQ(dump.size(), 1u);
  EXPECT_EQ(dump[0]["uid"], 4);
  EXPECT_EQ(dump[0]["mode"], 0);
  EXPECT_EQ(dump[0]["enabled"], true);

  // What cannot be a breakpoint is refused: a REPLACE hook, a node the tree does not have.
  reply = client.request('I', 3, {R"({"uid":2,"position":0,"mode":1,"once":false,"enabled":true,
                                      "desired_status":"SUCCESS"})"});
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->parts[0], "error");
  reply = client.request('I', 4, {R"({"uid":99,"position":0,"mode":0,"once":false,
                                      "enabled":true,"desired_status":"SKIPPED"})"});
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->parts[0], "error");
  reply = client.request('R', 5, {R"({"uid":5,"position":0})"});
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->parts[0], "error") << "no breakpoint on uid 5";

  // The Sleep starts: the tree stops there and Groot2 hears of it on the PUB socket: a header
  // with 'N' and the uid in decimal.
  zmq::context_t context;
  zmq::socket_t subscriber(context, zmq::socket_type::sub);
  subscriber.set(zmq::sockopt::linger, 0);
  subscriber.set(zmq::sockopt::rcvtimeo, 100);
  subscriber.set(zmq::sockopt::subscribe, "");
  subscriber.connect("tcp://127.0.0.1:" + std::to_string(port_ + 1));
  tree_.setTime(0.0);
  ASSERT_EQ(tree_.tickExactlyOnce(), bt::NodeStatus::kRunning);
  const std::optional<BreakpointHit> hit = debugger.takeHit();
  ASSERT_TRUE(hit);
  ASSERT_EQ(hit->node.uid, 4);
  std::vector<zmq::message_t> notification;
  // A subscription takes a moment to reach the publisher: the run's notice is sent again here
  // until it arrives.
  for (int attempt = 0; attempt < 30 && notification.empty(); ++attempt) {
    publisher_->breakpointReached(hit->node.uid);
    (void)zmq::recv_multipart(subscriber, std::back_inserter(notification));
  }
  ASSERT_EQ(notification.size(), 2u);
  ASSERT_EQ(notification[0].size(), 6u);
  EXPECT_EQ(notification[0].data<char>()[0], 2);
  EXPECT_EQ(notification[0].data<char>()[1], 'N');
  EXPECT_EQ(notification[1].to_string(), "4");

  // Unlock: the run resumes; remove_when_done removes the breakpoint.
  reply = client.request('U', 6, {R"({"uid":4,"position":0,"desired_status":"SKIPPED",
                                      "remove_when_done":true})"});
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 1u) << reply->parts[0];
  EXPECT_EQ(resumed, (std::vector<std::uint16_t>{4}));
  EXPECT_FALSE(debugger.has(4));
  reply = client.request('I', 7, {R"([{"uid":2,"position":0,"mode":0,"once":false,"enabled":true,
                                       "desired_status":"SKIPPED"},
                                      {"uid":5,"position":0,"mode":0,"once":true,"enabled":true,
                                       "desired_status":"SKIPPED"}])"});
  ASSERT_TRUE(reply);
  EXPECT_EQ(debugger.breakpoints().size(), 2u);
  reply = client.request('A', 8);
  ASSERT_TRUE(reply);
  EXPECT_TRUE(debugger.breakpoints().empty());
  tree_.removeObserver(&debugger);
}

TEST_F(Groot2PublisherTest, UnknownAndUnsupportedRequestsGetTheErrorReply) {
  ASSERT_NE(publisher_, nullptr);
  Client client(port_);
  std::optional<Reply> reply = client.request('Z', 1);
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 2u);
  EXPECT_EQ(reply->parts[0], "error");
  EXPECT_FALSE(reply->parts[1].empty());

  reply = client.request('I', 2, {R"({"uid":2,"position":0,"mode":0,"once":true,
                                      "enabled":true,"desired_status":"SUCCESS"})"});
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 2u);
  EXPECT_EQ(reply->parts[0], "error");
  EXPECT_NE(reply->parts[1].find("not supported"), std::string::npos) << reply->parts[1];

  // A blackboard request is answered, with an empty MessagePack map.
  reply = client.request('B', 3, {"Main"});
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->parts.size(), 2u);
  EXPECT_EQ(reply->parts[0].size(), 22u);
  EXPECT_EQ(reply->parts[1], std::string("\x80", 1));

  // The server still answers after the errors (the REP socket is in step).
  reply = client.request('S', 4);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->parts[0][1], 'S');
}

TEST_F(Groot2PublisherTest, ASecondPublisherOnTheSamePortSaysThePortIsInUse) {
  ASSERT_NE(publisher_, nullptr);
  try {
    Groot2Publisher second(tree_, factory_, "127.0.0.1", port_);
    FAIL() << "a second publisher bound port " << port_;
  } catch (const Groot2PortError& error) {
    EXPECT_NE(std::string(error.what()).find("port " + std::to_string(port_)), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("in use"), std::string::npos) << error.what();
  }
  // The first one goes on serving.
  Client client(port_);
  const std::optional<Reply> reply = client.request('T', 5);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->parts[0][1], 'T');
}

}  // namespace
}  // namespace evb::mission
