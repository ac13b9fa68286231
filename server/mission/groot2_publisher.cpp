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
#include <random>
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
    // Three bytes a node, in uid order: uid (2, little-endian) and its wire status (1).
    status_buffer.resize(3 * tree.nodes().size());
    for (const auto& node : tree.nodes()) {
      const std::size_t at = 3 * (node->uid() - 1u);
      status_buffer[at] = static_cast<char>(node->uid() & 0xff);
      status_buffer[at + 1] = static_cast<char>(node->uid() >> 8);
      status_buffer[at + 2] = static_cast<char>(node->status());
    }
    for (zmq::socket_t* socket : {&requests, &notifications}) {
      socket->set(zmq::sockopt::linger, 0);
      socket->set(zmq::sockopt::rcvtimeo, kReceiveTimeoutMs);
      socket->set(zmq::sockopt::sndtimeo, kSendTimeoutMs);
    }
    bind(requests, host, port);
    bind(notifications, host, port + 1);
    thread = std::thread([this] { serve(); });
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
    // The reply's header: the request's type and id, our protocol and the tree's id.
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
      case kStatus: {
        std::lock_guard lock(status_mutex);
        reply.emplace_back(status_buffer.data(), status_buffer.size());
        return reply;
      }
      case kBlackboard: {
        if (request.size() != 2) return error("a blackboard request has 2 parts");
        // Our blackboards belong to the ticking thread and hold values without a JSON form, so
        // this publisher shows none: an empty MessagePack map keeps Groot2's view valid.
        const std::vector<std::uint8_t> empty =
            nlohmann::json::to_msgpack(nlohmann::json::object());
        reply.emplace_back(empty.data(), empty.size());
        return reply;
      }
      case kHooksDump:
        reply.emplace_back(std::string_view("[]"));
        return reply;
      case kRemoveAllHooks:
      case kDisableAllHooks:
        return reply;  // there are none: done
      case kHookInsert:
      case kHookRemove:
      case kBreakpointUnlock:
        return error("breakpoints and hooks are not supported by this publisher");
      case kToggleRecording:
      case kGetTransitions:
        return error("recording is not supported by this publisher");
      default:
        return error(std::string("request not recognized: '") + type + "'");
    }
  }

  static std::vector<zmq::message_t> error(const std::string& message) {
    std::vector<zmq::message_t> reply;
    reply.emplace_back(std::string_view("error"));
    reply.emplace_back(message.data(), message.size());
    return reply;
  }

  const std::string tree_xml;
  const std::array<char, kTreeIdSize> tree_id;
  std::mutex status_mutex;
  std::string status_buffer;  // guarded by status_mutex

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

void Groot2Publisher::onStatusChange(const bt::StatusChange& change) {
  const std::size_t at = 3 * (change.uid - 1u) + 2;
  std::lock_guard lock(impl_->status_mutex);
  if (at < impl_->status_buffer.size()) {
    impl_->status_buffer[at] = static_cast<char>(wireStatus(change.status, change.previous));
  }
}

}  // namespace evb::mission
