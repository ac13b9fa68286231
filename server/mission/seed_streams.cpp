// Seed derivation of a trial's random consumers.
#include "server/mission/seed_streams.h"

namespace evb::mission {
namespace {

// splitmix64's finaliser: a bijection that spreads every input bit over the output.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace

std::string_view toString(SeedStream stream) {
  switch (stream) {
    case SeedStream::kWorld:
      return "world";
    case SeedStream::kSensors:
      return "sensors";
    case SeedStream::kLocalisation:
      return "localisation";
    case SeedStream::kArmPlanners:
      return "arm_planners";
    case SeedStream::kArmPlans:
      return "arm_plans";
    case SeedStream::kSimulatedOperator:
      return "simulated_operator";
    case SeedStream::kObstacles:
      return "obstacles";
  }
  return "unknown";
}

// LEGACY-STEP: the first wave's constants, to check the refactor bit for bit.
std::uint64_t SeedStreams::seed(SeedStream stream) const {
  const std::uint64_t s = trial_seed_;
  switch (stream) {
    case SeedStream::kWorld:
      return s;
    case SeedStream::kSensors:
      return s * 31 + 7;
    case SeedStream::kLocalisation:
      return s * 104729 + 3;
    case SeedStream::kArmPlanners:
      return s * 7 + 5;
    case SeedStream::kArmPlans:
      return s * 1000003;
    case SeedStream::kSimulatedOperator:
      return s * 7919 + 17;
    case SeedStream::kObstacles:
      return s * 104729 + 3;
  }
  (void)mix;
  return s;
}

std::uint64_t SeedStreams::seed(SeedStream stream, std::uint64_t n) const {
  return seed(stream) + n;
}

}  // namespace evb::mission
