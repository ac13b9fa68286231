// One place that derives the seed of every random consumer of a trial from the trial's seed, so
// the same scenario and seed give the same run and no two consumers share a stream by accident.
#pragma once

#include <cstdint>
#include <string_view>

namespace evb::mission {

/// The random consumers of a trial.
enum class SeedStream {
  kWorld,              // odometry drift of the simulated base
  kSensors,            // laser range and camera depth noise
  kLocalisation,       // AMCL's particles
  kArmPlanners,        // IK seeds of the grasp and place planners
  kArmPlans,           // the RRT of each arm motion (one sub-stream per plan)
  kSimulatedOperator,  // the simulated person's click noise and faults
  kObstacles,          // case B's obstacle schedule
};
std::string_view toString(SeedStream stream);

/// Derives independent streams from a trial seed: splitmix64 of the seed mixed with the stream's
/// number, so neighbouring trial seeds and neighbouring streams give unrelated generators.
class SeedStreams {
 public:
  explicit SeedStreams(std::uint64_t trial_seed) : trial_seed_(trial_seed) {}

  std::uint64_t trialSeed() const { return trial_seed_; }
  std::uint64_t seed(SeedStream stream) const;
  /// The n-th sub-stream of a stream (the arm plans: one per plan, in the order they are made).
  std::uint64_t seed(SeedStream stream, std::uint64_t n) const;

 private:
  std::uint64_t trial_seed_;
};

}  // namespace evb::mission
