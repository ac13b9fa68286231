// Runs a piece of a test in a forked child, so an input that crashes (stack overflow), hangs or
// eats all memory fails the test instead of killing or stalling the whole test binary.
#pragma once

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <functional>
#include <string>

#include "tests/support/sanitizer.h"

namespace evb::bt::testing {

struct ChildOutcome {
  bool exited = false;  // ended by _exit (else by a signal)
  int code = -1;        // exit code when exited
  int signal = 0;       // the signal that ended it otherwise (SIGALRM: the time limit)
  std::string describe() const {
    if (exited) return "the child exited with code " + std::to_string(code);
    if (signal == SIGALRM) return "the child timed out";
    return "the child died of signal " + std::to_string(signal);
  }
};

/// Runs `body` in a child with a time limit (seconds) and a 2 GiB address-space limit (not under
/// AddressSanitizer, whose shadow memory alone maps terabytes; its allocator refuses huge
/// allocations itself). The child exits 0 when `body` returns true, 1 when it returns false or
/// throws.
inline ChildOutcome runInChild(const std::function<bool()>& body, unsigned seconds = 20) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    alarm(seconds);
    if (!::evb::testing::kBuiltWithAddressSanitizer) {
      rlimit limit{};
      limit.rlim_cur = limit.rlim_max = rlim_t{2} << 30;
      setrlimit(RLIMIT_AS, &limit);
    }
    bool ok = false;
    try {
      ok = body();
    } catch (...) {
      ok = false;
    }
    std::fflush(nullptr);
    _exit(ok ? 0 : 1);
  }
  ChildOutcome outcome;
  if (pid < 0) return outcome;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return outcome;
  }
  if (WIFEXITED(status)) {
    outcome.exited = true;
    outcome.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    outcome.signal = WTERMSIG(status);
  }
  return outcome;
}

}  // namespace evb::bt::testing
