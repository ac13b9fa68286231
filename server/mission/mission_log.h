// The mission layer's logger ("robot"): what the robot does and why, at debug and info level.
#pragma once

#include <spdlog/spdlog.h>

#include <memory>

namespace evb::mission {

inline std::shared_ptr<spdlog::logger> missionLog() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto existing = spdlog::get("robot");
    return existing ? existing : spdlog::default_logger()->clone("robot");
  }();
  return instance;
}

}  // namespace evb::mission
