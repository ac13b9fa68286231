// Part class names are the keys of scenario files and reports: they must round-trip.
#include "sim/types.h"

#include <gtest/gtest.h>

namespace evb::sim {
namespace {

TEST(PartClassNames, RoundTripThroughStrings) {
  for (PartClass part_class : kAllPartClasses) {
    auto parsed = partClassFromString(toString(part_class));
    ASSERT_TRUE(parsed.has_value()) << toString(part_class);
    EXPECT_EQ(*parsed, part_class);
  }
  EXPECT_EQ(toString(PartClass::kBatteryModule), "battery_module");
}

TEST(PartClassNames, UnknownNameIsRejected) {
  EXPECT_FALSE(partClassFromString("battery").has_value());
  EXPECT_FALSE(partClassFromString("").has_value());
}

}  // namespace
}  // namespace evb::sim
