// The Groot2 protocol as BehaviorTree.CPP 4.x speaks it (docs/bt.md, "Live monitoring with
// Groot2"): every request and reply is a multipart ZeroMQ message whose first part is a fixed
// header; an error is the two parts "error" and its message.
#include "server/mission/groot2_publisher.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "bt/tree.h"
#include "server/mission/groot_tree.h"

namespace evb::mission {
namespace {

constexpr std::uint8_t kProtocolId = 2;
// A request's header: protocol id (1 byte), request type (1 character), request id (4 bytes,
// little-endian). A reply repeats it and adds the 16 bytes of the tree's random UUID.
constexpr std::size_t kRequestHeaderSize = 6;
constexpr std::size_t kTreeIdSize = 16;
// Groot2 shows an IDLE node with the status it left (faded): IDLE is sent as 10 + that status.
constexpr std::uint8_t kIdleAfterOffset = 10;
// The serving thread wakes this often to see whether it should end.
constexpr int kReceiveTimeoutMs = 100;
// A reply Groot2 does not collect must not hold the thread for ever.
constexpr int kSendTimeoutMs = 1000;

enum Request : char {
  kFullTree = 'T',
  kStatus = 'S',
  kBlackboard = 'B',
  kHookInsert = 'I',
  kHookRemove = 'R',
  kBreakpointUnlock = 'U',
  kHooksDump = 'D',
  kRemoveAllHooks = 'A',
  kDisableAllHooks = 'X',
  kToggleRecording = 'r',
  kGetTransitions = 't',
};

std::array<char, kTreeIdSize> randomUuid() {
  std::random_device device;
  std::array<char, kTreeIdSize> id{};
  for (char& byte : id) byte = static_cast<char>(device() & 0xff);
  id[6] = static_cast<char>((id[6] & 0x0f) | 0x40);  // version 4
  id[8] = static_cast<char>((id[8] & 0x3f) | 0x80);  // RFC 4122 variant
  return id;
}

std::uint8_t wireStatus(bt::NodeStatus status, bt::NodeStatus previous) {
  if (status != bt::NodeStatus::kIdle) return static_cast<std::uint8_t>(status);
  return static_cast<std::uint8_t>(kIdleAfterOffset + static_cast<std::uint8_t>(previous));
}

}  // namespace

struct Groot2Publisher::Impl {
  Impl(const bt::Tree& tree, const bt::Factory& factory, const std::string& host, int port)
      : tree_xml(grootTreeXml(tree, factory)),
        tree_id(randomUuid()),
        requests(context, zmq::socket_type::rep),
        notifications(context, zmq::socket_type::pub) {
    if (port < 1 || port > 65534) {
      throw std::invalid_argument("Groot2 port " + std::to_string(port) +
                                  " is outside 1..65534 (it uses the port and the next one)");
    }
    status_buffer = statusBuffer(tree);
    for (zmq::socket_t* socket : {&requests, &notifications}) {
      socket->set(zmq::sockopt::linger, 0);
      socket->set(zmq::sockopt::rcvtimeo, kReceiveTimeoutMs);
      socket->set(zmq::sockopt::sndtimeo, kSendTimeoutMs);
    }
    bind(requests, host, port);
    bind(notifications, host, port + 1);
    thread = std::thread([this] { serve(); });
  }

  // Three bytes a node, in uid order: uid (2, little-endian) and its wire status (1).
  static std::string statusBuffer(const bt::Tree& tree) {
    std::string buffer(3 * tree.nodes().size(), '\0');
    for (const auto& node : tree.nodes()) {
      const std::size_t at = 3 * (node->uid() - 1u);
      buffer[at] = static_cast<char>(node->uid() & 0xff);
      buffer[at + 1] = static_cast<char>(node->uid() >> 8);
      buffer[at + 2] = static_cast<char>(node->status());
    }
    return buffer;
  }

  ~Impl() {
    active = false;
    context.shutdown();  // ends a blocking receive at once
    if (thread.joinable()) thread.join();
  }

  static void bind(zmq::socket_t& socket, const std::string& host, int port) {
    try {
      socket.bind("tcp://" + host + ":" + std::to_string(port));
    } catch (const zmq::error_t& error) {
      const std::string where = "Groot2 port " + std::to_string(port) + " on " + host;
      if (error.num() == EADDRINUSE) throw Groot2PortError(where + " is in use");
      throw Groot2PortError("cannot bind " + where + ": " + error.what());
    }
  }

  void serve() {
    while (active) {
      std::vector<zmq::message_t> request;
      try {
        if (!zmq::recv_multipart(requests, std::back_inserter(request))) continue;  // timeout
      } catch (const zmq::error_t&) {
        break;  // the context was shut down
      }
      std::vector<zmq::message_t> reply = answer(request);
      try {
        zmq::send_multipart(requests, reply);
      } catch (const zmq::error_t&) {
        break;
      }
    }
  }

  std::vector<zmq::message_t> answer(const std::vector<zmq::message_t>& request) {
    if (request.empty() || request[0].size() != kRequestHeaderSize) {
      return error("wrong request header: expected " + std::to_string(kRequestHeaderSize) +
                   " bytes");
    }
    const auto* header = request[0].data<char>();
    const char type = header[1];
    // Hooks go to the run, which may take a tick to answer: not under the status lock, which
    // the ticking thread takes on every status change.
    if (type == kHookInsert || type == kHookRemove || type == kBreakpointUnlock ||
        type == kHooksDump || type == kRemoveAllHooks || type == kDisableAllHooks) {
      return answerHook(type, request);
    }
    // The reply's header: the request's type and id, our protocol and the tree's id.
    // One lock for the whole answer: a reload swaps the tree, its id and its statuses together.
    std::lock_guard lock(status_mutex);
    std::string reply_header(kRequestHeaderSize + kTreeIdSize, '\0');
    reply_header[0] = static_cast<char>(kProtocolId);
    std::copy(header + 1, header + kRequestHeaderSize, reply_header.begin() + 1);
    std::copy(tree_id.begin(), tree_id.end(), reply_header.begin() + kRequestHeaderSize);

    std::vector<zmq::message_t> reply;
    reply.emplace_back(reply_header.data(), reply_header.size());
    switch (type) {
      case kFullTree:
        reply.emplace_back(tree_xml.data(), tree_xml.size());
        return reply;
      case kStatus:
        reply.emplace_back(status_buffer.data(), status_buffer.size());
        return reply;
      case kBlackboard: {
        if (request.size() != 2) return error("a blackboard request has 2 parts");
        // Our blackboards belong to the ticking thread and hold values without a JSON form, so
        // this publisher shows none: an empty MessagePack map keeps Groot2's view valid.
        const std::vector<std::uint8_t> empty =
            nlohmann::json::to_msgpack(nlohmann::json::object());
        reply.emplace_back(empty.data(), empty.size());
        return reply;
      }
      case kToggleRecording:
      case kGetTransitions:
        return error("recording is not supported by this publisher");
      default:
        return error(std::string("request not recognized: '") + type + "'");
    }
  }

  std::vector<zmq::message_t> replyHeader(const std::vector<zmq::message_t>& request) {
    const auto* header = request[0].data<char>();
    std::string reply_header(kRequestHeaderSize + kTreeIdSize, '\0');
    reply_header[0] = static_cast<char>(kProtocolId);
    std::copy(header + 1, header + kRequestHeaderSize, reply_header.begin() + 1);
    {
      std::lock_guard lock(status_mutex);
      std::copy(tree_id.begin(), tree_id.end(), reply_header.begin() + kRequestHeaderSize);
    }
    std::vector<zmq::message_t> reply;
    reply.emplace_back(reply_header.data(), reply_header.size());
    return reply;
  }

  // Groot2's hooks as the run's breakpoints: a BREAKPOINT hook (mode 0) before a node's tick
  // (position 0) pauses the run when the node starts; the run cannot stand in for a node
  // (REPLACE, or an unlock's SUCCESS/FAILURE), so those are refused or tick the node normally.
  std::vector<zmq::message_t> answerHook(char type, const std::vector<zmq::message_t>& request) {
    Groot2Breakpoints run;
    {
      std::lock_guard lock(status_mutex);
      run = breakpoints;
    }
    if (!run.add) return error("breakpoints and hooks are not supported by this publisher");
    std::vector<zmq::message_t> reply = replyHeader(request);
    if (type == kHooksDump) {
      nlohmann::json hooks = nlohmann::json::array();
      for (const std::uint16_t uid : run.list()) {
        hooks.push_back({{"uid", uid},
                         {"position", 0},
                         {"mode", 0},
                         {"once", once.contains(uid)},
                         {"enabled", true},
                         {"desired_status", "SKIPPED"}});
      }
      const std::string text = hooks.dump();
      reply.emplace_back(text.data(), text.size());
      return reply;
    }
    if (type == kRemoveAllHooks || type == kDisableAllHooks) {
      once.clear();
      run.clear();
      return reply;
    }
    if (request.size() != 2) return error("must be 2 parts message");
    const nlohmann::json body = nlohmann::json::parse(request[1].to_string(), nullptr, false);
    if (body.is_discarded()) return error("the hook is not JSON");
    const auto uidOf = [](const nlohmann::json& hook) -> std::optional<std::uint16_t> {
      if (!hook.is_object() || !hook.contains("uid") || !hook["uid"].is_number_unsigned() ||
          hook["uid"].get<std::uint64_t>() > 0xffff) {
        return std::nullopt;
      }
      return hook["uid"].get<std::uint16_t>();
    };
    if (type == kHookInsert) {
      for (const nlohmann::json& hook : body.is_array() ? body : nlohmann::json::array({body})) {
        const std::optional<std::uint16_t> uid = uidOf(hook);
        if (!uid) return error("a hook needs an unsigned 16-bit 'uid'");
        if (hook.value("mode", 0) != 0 || hook.value("position", 0) != 0) {
          return error(
              "only breakpoint hooks before a node's tick (mode 0, position 0) are "
              "supported: they pause the run as its breakpoints do");
        }
        if (!hook.value("enabled", true)) {
          run.remove(*uid);  // a disabled hook does nothing
          continue;
        }
        if (!run.add(*uid)) return error("Node ID not found");
        if (hook.value("once", false)) once.insert(*uid);
      }
      return reply;
    }
    const std::optional<std::uint16_t> uid = uidOf(body);
    if (!uid) return error("a hook request needs an unsigned 16-bit 'uid'");
    if (type == kHookRemove) {
      once.erase(*uid);
      if (!run.remove(*uid)) return error("Node ID not found");
      run.resume(*uid);
      return reply;
    }
    // Unlock: the node ticks as usual (the run cannot impose its result).
    if (body.value("remove_when_done", false) || once.contains(*uid)) {
      once.erase(*uid);
      run.remove(*uid);
    }
    run.resume(*uid);
    return reply;
  }

  static std::vector<zmq::message_t> error(const std::string& message) {
    std::vector<zmq::message_t> reply;
    reply.emplace_back(std::string_view("error"));
    reply.emplace_back(message.data(), message.size());
    return reply;
  }

  std::mutex status_mutex;  // guards the three below
  std::string tree_xml;
  std::array<char, kTreeIdSize> tree_id;  // a new one for a new tree: Groot2 asks for it again
  std::string status_buffer;
  Groot2Breakpoints breakpoints;  // guarded by status_mutex
  std::set<std::uint16_t> once;   // the serving thread's: hooks removed after their first stop
  std::mutex notify_mutex;        // the PUB socket is used by the ticking thread only, but
                                  // zmq sockets must never be shared unguarded

  zmq::context_t context;
  zmq::socket_t requests;       // REP: Groot2's requests
  zmq::socket_t notifications;  // PUB: where BehaviorTree.CPP announces breakpoints (none here)
  std::atomic<bool> active{true};
  std::thread thread;
};

Groot2Publisher::Groot2Publisher(const bt::Tree& tree, const bt::Factory& factory,
                                 const std::string& host, int port)
    : impl_(std::make_unique<Impl>(tree, factory, host, port)) {}

Groot2Publisher::~Groot2Publisher() = default;

void Groot2Publisher::setTree(const bt::Tree& tree, const bt::Factory& factory) {
  std::string xml = grootTreeXml(tree, factory);
  std::string statuses = Impl::statusBuffer(tree);
  std::lock_guard lock(impl_->status_mutex);
  impl_->tree_xml = std::move(xml);
  impl_->tree_id = randomUuid();
  impl_->status_buffer = std::move(statuses);
}

void Groot2Publisher::setBreakpoints(Groot2Breakpoints breakpoints) {
  std::lock_guard lock(impl_->status_mutex);
  impl_->breakpoints = std::move(breakpoints);
}

void Groot2Publisher::breakpointReached(std::uint16_t uid) {
  // Two parts: a request-style header (protocol, 'N', a random id) and the node's uid in decimal.
  static thread_local std::mt19937 random{std::random_device{}()};
  std::string header(kRequestHeaderSize, '\0');
  header[0] = static_cast<char>(kProtocolId);
  header[1] = 'N';
  const std::uint32_t id = random();
  for (int i = 0; i < 4; ++i) header[2 + i] = static_cast<char>((id >> (8 * i)) & 0xff);
  const std::string node = std::to_string(uid);
  std::vector<zmq::message_t> message;
  message.emplace_back(header.data(), header.size());
  message.emplace_back(node.data(), node.size());
  std::lock_guard lock(impl_->notify_mutex);
  try {
    zmq::send_multipart(impl_->notifications, message, zmq::send_flags::dontwait);
  } catch (const zmq::error_t&) {
    // Nobody subscribed, or the context is ending: the run does not wait for Groot2.
  }
}

void Groot2Publisher::onStatusChange(const bt::StatusChange& change) {
  const std::size_t at = 3 * (change.uid - 1u) + 2;
  std::lock_guard lock(impl_->status_mutex);
  if (at < impl_->status_buffer.size()) {
    impl_->status_buffer[at] = static_cast<char>(wireStatus(change.status, change.previous));
  }
}

}  // namespace evb::mission
