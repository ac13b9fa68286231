// The "sim" logger the World's pieces share (the registered one if the application made it, else
// a clone of the default logger).
#pragma once

#include <spdlog/spdlog.h>

#include <memory>

namespace evb::sim::detail {

inline std::shared_ptr<spdlog::logger> worldLogger() {
  // An inline function's static is one object program-wide: every piece logs through the same one.
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto existing = spdlog::get("sim");
    return existing ? existing : spdlog::default_logger()->clone("sim");
  }();
  return instance;
}

}  // namespace evb::sim::detail
