// SeedStreams: the seeds of a trial's random consumers, derived from the trial's seed.
#include "server/mission/seed_streams.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace evb::mission {
namespace {

constexpr SeedStream kAllStreams[] = {
    SeedStream::kWorld,       SeedStream::kSensors,  SeedStream::kLocalisation,
    SeedStream::kArmPlanners, SeedStream::kArmPlans, SeedStream::kSimulatedOperator,
    SeedStream::kObstacles,
};

// Trial seeds as the runs use them (1, 2, ...) and a few others.
const std::vector<std::uint64_t> kTrialSeeds = {
    0, 1, 2, 3, 7, 42, 1000, 0xdeadbeefull, 0xffffffffffffffffull};

TEST(SeedStreams, TheTrialSeedIsKept) {
  EXPECT_EQ(SeedStreams(42).trialSeed(), 42u);
  EXPECT_EQ(SeedStreams(0).trialSeed(), 0u);
}

TEST(SeedStreams, TheSameTrialSeedGivesTheSameStreamSeeds) {
  for (const std::uint64_t trial : kTrialSeeds) {
    const SeedStreams a(trial), b(trial);
    for (const SeedStream stream : kAllStreams) {
      EXPECT_EQ(a.seed(stream), b.seed(stream)) << trial << " " << toString(stream);
      for (std::uint64_t n = 0; n < 5; ++n) {
        EXPECT_EQ(a.seed(stream, n), b.seed(stream, n)) << trial << " " << toString(stream);
      }
    }
  }
}

TEST(SeedStreams, DifferentTrialSeedsGiveDifferentStreamSeeds) {
  for (const SeedStream stream : kAllStreams) {
    std::set<std::uint64_t> seen;
    for (const std::uint64_t trial : kTrialSeeds) seen.insert(SeedStreams(trial).seed(stream));
    EXPECT_EQ(seen.size(), kTrialSeeds.size()) << toString(stream);
  }
}

TEST(SeedStreams, DifferentStreamsOfOneTrialDiffer) {
  for (const std::uint64_t trial : kTrialSeeds) {
    const SeedStreams seeds(trial);
    for (std::size_t i = 0; i < std::size(kAllStreams); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        EXPECT_NE(seeds.seed(kAllStreams[i]), seeds.seed(kAllStreams[j]))
            << "trial seed " << trial << ": " << toString(kAllStreams[j]) << " and "
            << toString(kAllStreams[i]) << " share the seed " << seeds.seed(kAllStreams[i]);
      }
    }
  }
}

TEST(SeedStreams, TheNthSubStreamDiffersFromTheNext) {
  for (const std::uint64_t trial : kTrialSeeds) {
    const SeedStreams seeds(trial);
    for (const SeedStream stream : kAllStreams) {
      std::set<std::uint64_t> seen;
      for (std::uint64_t n = 0; n < 200; ++n) {
        EXPECT_NE(seeds.seed(stream, n), seeds.seed(stream, n + 1))
            << trial << " " << toString(stream) << " " << n;
        seen.insert(seeds.seed(stream, n));
      }
      EXPECT_EQ(seen.size(), 200u) << "sub-streams repeat: " << trial << " " << toString(stream);
    }
  }
}

TEST(SeedStreams, ToStringNamesEachStream) {
  EXPECT_EQ(toString(SeedStream::kWorld), "world");
  EXPECT_EQ(toString(SeedStream::kSensors), "sensors");
  EXPECT_EQ(toString(SeedStream::kLocalisation), "localisation");
  EXPECT_EQ(toString(SeedStream::kArmPlanners), "arm_planners");
  EXPECT_EQ(toString(SeedStream::kArmPlans), "arm_plans");
  EXPECT_EQ(toString(SeedStream::kSimulatedOperator), "simulated_operator");
  EXPECT_EQ(toString(SeedStream::kObstacles), "obstacles");
  std::set<std::string> names;
  for (const SeedStream stream : kAllStreams) names.emplace(toString(stream));
  EXPECT_EQ(names.size(), std::size(kAllStreams));
}

}  // namespace
}  // namespace evb::mission
