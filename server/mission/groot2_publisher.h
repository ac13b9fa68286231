// Live monitoring of a running tree in Groot2: the Groot2 protocol of BehaviorTree.CPP 4.x over
// ZeroMQ, answered on the publisher's own thread so that Groot2 never slows the tick.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bt/observer.h"

namespace evb::bt {
class Factory;
class Tree;
}  // namespace evb::bt

namespace evb::mission {

/// A publisher's port cannot be bound; the message names the host and the port
/// ("Groot2 port 5555 on 127.0.0.1 is in use").
struct Groot2PortError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// What Groot2's breakpoint hooks act on: the run's own breakpoints (docs/bt.md). Called on the
/// publisher's thread; each may wait for the run's next tick.
struct Groot2Breakpoints {
  std::function<bool(std::uint16_t uid)> add;     // false: the tree has no such node
  std::function<bool(std::uint16_t uid)> remove;  // false: no breakpoint there
  std::function<void()> clear;                    // every breakpoint removed, the run resumed
  std::function<void(std::uint16_t uid)> resume;  // resumes the run if it is paused at uid
  std::function<std::vector<std::uint16_t>()> list;
};

/// Answers Groot2's requests about one tree as BehaviorTree.CPP's Groot2Publisher does: requests
/// on a REP socket on `port`, a PUB socket on `port + 1`. Supported: the tree (FULLTREE), every
/// node's status (STATUS); BLACKBOARD answers an empty map; with setBreakpoints, breakpoint hooks
/// before a node's tick become the run's breakpoints (others, and recording, are answered with
/// the protocol's error). Observing only stores a status byte under a mutex.
class Groot2Publisher : public bt::StatusObserver {
 public:
  /// Writes the tree's XML, binds both ports on `host` and starts serving. Throws
  /// Groot2PortError when a port is taken, std::invalid_argument for a port outside 1..65534.
  /// The tree and factory are read only here; add the publisher to the tree as an observer.
  Groot2Publisher(const bt::Tree& tree, const bt::Factory& factory, const std::string& host,
                  int port);
  ~Groot2Publisher() override;
  Groot2Publisher(const Groot2Publisher&) = delete;
  Groot2Publisher& operator=(const Groot2Publisher&) = delete;

  /// The run replaced its tree: FULLTREE and STATUS describe `tree` from now on, under a new
  /// tree id (so Groot2 fetches the new tree). Call it on the ticking thread.
  void setTree(const bt::Tree& tree, const bt::Factory& factory);

  /// Lets Groot2 set breakpoints; without it hook requests get the protocol's error.
  void setBreakpoints(Groot2Breakpoints breakpoints);
  /// Tells Groot2 the run paused at a breakpoint on `uid` (the PUB socket's notification). Call
  /// it on the ticking thread.
  void breakpointReached(std::uint16_t uid);

  void onStatusChange(const bt::StatusChange& change) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::mission
