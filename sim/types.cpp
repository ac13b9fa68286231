// Names of the part classes, shared by scenario files, reports and the API.
#include "sim/types.h"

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

}  // namespace evb::sim
