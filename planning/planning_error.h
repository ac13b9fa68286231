// The one exception type of the planning module: thrown while loading assets (URDF, JSON) or on
// malformed input; its message names the file or JSON path and what was expected.
#pragma once

#include <stdexcept>
#include <string>

namespace evb::planning {

/// Raised for unreadable or inconsistent planning inputs (robot model, maps, limits).
/// Planning failures at run time are not exceptions: they come back as a reason in a result.
class PlanningError : public std::runtime_error {
 public:
  explicit PlanningError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace evb::planning
