// PartLedger: the report's per-part logs and the naming of detected parts.
#include "server/mission/part_ledger.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace evb::mission {
namespace {

using sim::PartClass;

TEST(PartLedger, ALogIsCreatedEmptyOnFirstUse) {
  PartLedger ledger;
  EXPECT_TRUE(ledger.logs().empty());
  PartLog& log = ledger.log("battery_module_1");
  ASSERT_EQ(ledger.logs().size(), 1u);
  EXPECT_EQ(ledger.logs().begin()->first, "battery_module_1");
  EXPECT_EQ(log.attempts, 0);
  EXPECT_EQ(log.detections, 0);
  EXPECT_FALSE(log.given_up);
  EXPECT_TRUE(log.give_up_reason.empty());
  EXPECT_TRUE(log.last_failure.empty());
  EXPECT_EQ(log.first_request_time_s, -1.0);
  EXPECT_EQ(log.release_time_s, -1.0);
  EXPECT_FALSE(log.dropped);
}

TEST(PartLedger, TheSamePartGetsTheSameLog) {
  PartLedger ledger;
  ++ledger.log("l_bracket_2").attempts;
  ledger.log("l_bracket_2").release_time_s = 12.5;
  ++ledger.log("l_bracket_3").detections;
  EXPECT_EQ(&ledger.log("l_bracket_2"), &ledger.log("l_bracket_2"));
  EXPECT_EQ(ledger.logs().size(), 2u);
  EXPECT_EQ(ledger.logs().at("l_bracket_2").attempts, 1);
  EXPECT_EQ(ledger.logs().at("l_bracket_2").release_time_s, 12.5);
  EXPECT_EQ(ledger.logs().at("l_bracket_3").detections, 1);
  EXPECT_EQ(ledger.logs().at("l_bracket_3").attempts, 0);
}

TEST(PartLedger, GivenUpIsFalseForAnUnknownPartAndCreatesNoLog) {
  const PartLedger ledger;
  EXPECT_FALSE(ledger.givenUp("cover_plate_a_1"));
  EXPECT_TRUE(ledger.logs().empty());
}

TEST(PartLedger, GivenUpFollowsThePartsLog) {
  PartLedger ledger;
  ++ledger.log("cover_plate_a_1").attempts;
  EXPECT_FALSE(ledger.givenUp("cover_plate_a_1"));
  ledger.log("cover_plate_a_1").given_up = true;
  ledger.log("cover_plate_a_1").give_up_reason = "grasp: no_ik";
  EXPECT_TRUE(ledger.givenUp("cover_plate_a_1"));
  EXPECT_FALSE(ledger.givenUp("cover_plate_a_2"));
}

TEST(PartLedger, NameDetectedAsksTheIdentifier) {
  struct Call {
    PartClass part_class;
    Eigen::Vector3d p_W;
  };
  std::vector<Call> calls;
  PartLedger ledger([&](PartClass part_class, const Eigen::Isometry3d& X_WO) {
    calls.push_back({part_class, X_WO.translation()});
    return X_WO.translation().x() > 0.0 ? "battery_module_2" : "battery_module_5";
  });
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = Eigen::Vector3d(0.4, -0.1, 0.75);
  EXPECT_EQ(ledger.nameDetected(PartClass::kBatteryModule, X_WO), "battery_module_2");
  X_WO.translation().x() = -0.4;
  EXPECT_EQ(ledger.nameDetected(PartClass::kLBracket, X_WO), "battery_module_5");
  ASSERT_EQ(calls.size(), 2u);
  EXPECT_EQ(calls[0].part_class, PartClass::kBatteryModule);
  EXPECT_TRUE(calls[0].p_W.isApprox(Eigen::Vector3d(0.4, -0.1, 0.75)));
  EXPECT_EQ(calls[1].part_class, PartClass::kLBracket);
  EXPECT_EQ(calls[1].p_W.x(), -0.4);
  EXPECT_TRUE(ledger.logs().empty()) << "naming a part does not log it";
}

TEST(PartLedger, NameDetectedWithoutAnIdentifierIsEmpty) {
  const PartLedger ledger;
  EXPECT_EQ(ledger.nameDetected(PartClass::kCoverPlateB, Eigen::Isometry3d::Identity()), "");
  const PartLedger empty_identifier{PartLedger::Identifier{}};
  EXPECT_EQ(empty_identifier.nameDetected(PartClass::kCoverPlateB, Eigen::Isometry3d::Identity()),
            "");
}

}  // namespace
}  // namespace evb::mission
