// Private to sim (sensors): a small, fast, seedable random source for sensor noise, identical on
// every platform (std::normal_distribution is not), keyed by (seed, stream, counter).
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace evb::sim {

/// SplitMix64 finaliser: a good 64-bit mix, used to derive independent streams from keys.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// Standard normal samples from a SplitMix64 stream (Box-Muller, two samples per draw).
class GaussianSource {
 public:
  GaussianSource(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter)
      : state_(mix64(mix64(seed ^ 0x5851f42d4c957f2dull) ^ mix64(mix64(stream) + counter))) {}

  float next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const std::uint64_t bits = nextBits();
    // 24-bit uniforms; u1 in (0, 1] so the log is finite.
    const float u1 = (static_cast<float>(bits >> 40) + 1.0f) * (1.0f / 16777216.0f);
    const float u2 = static_cast<float>((bits >> 8) & 0xffffff) * (1.0f / 16777216.0f);
    const float radius = std::sqrt(-2.0f * std::log(u1));
    const float angle = 2.0f * std::numbers::pi_v<float> * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  std::uint64_t nextBits() {
    state_ += 0x9e3779b97f4a7c15ull;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }

  std::uint64_t state_;
  float spare_ = 0.f;
  bool has_spare_ = false;
};

}  // namespace evb::sim
