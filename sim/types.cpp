// Names of the part classes, shared by scenario files, reports and the API; trajectory sampling.
#include "sim/types.h"

#include <algorithm>

namespace evb::sim {

std::string_view toString(PartClass part_class) {
  switch (part_class) {
    case PartClass::kCoverPlateA:
      return "cover_plate_a";
    case PartClass::kCoverPlateB:
      return "cover_plate_b";
    case PartClass::kBatteryModule:
      return "battery_module";
    case PartClass::kLBracket:
      return "l_bracket";
  }
  return "unknown";
}

std::optional<PartClass> partClassFromString(std::string_view name) {
  for (PartClass part_class : kAllPartClasses) {
    if (toString(part_class) == name) return part_class;
  }
  return std::nullopt;
}

ArmConfig JointTrajectory::positionAt(double t_s) const {
  if (times_s.empty()) return ArmConfig::Zero();
  if (t_s <= times_s.front()) return positions_rad.front();
  if (t_s >= times_s.back()) return positions_rad.back();
  const auto it = std::upper_bound(times_s.begin(), times_s.end(), t_s);
  const std::size_t i = static_cast<std::size_t>(it - times_s.begin()) - 1;
  const double h = times_s[i + 1] - times_s[i];
  if (h <= 0.0) return positions_rad[i + 1];
  const double s = (t_s - times_s[i]) / h;
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * positions_rad[i] + (s3 - 2 * s2 + s) * h * velocities_radps[i] +
         (-2 * s3 + 3 * s2) * positions_rad[i + 1] + (s3 - s2) * h * velocities_radps[i + 1];
}

}  // namespace evb::sim
