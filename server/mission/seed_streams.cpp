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

std::uint64_t SeedStreams::seed(SeedStream stream) const {
  return mix(mix(trial_seed_) ^ (static_cast<std::uint64_t>(stream) + 1));
}

std::uint64_t SeedStreams::seed(SeedStream stream, std::uint64_t n) const {
  return mix(seed(stream) ^ mix(n));
}

}  // namespace evb::mission
