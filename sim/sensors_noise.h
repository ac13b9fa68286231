// Private to sim (sensors): a small, fast, seedable random source for sensor noise, identical on
// every platform (std::normal_distribution is not), keyed by (seed, stream, counter).
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace evb::sim {

/// SplitMix64 finaliser: a good 64-bit mix, used to derive independent streams from keys.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// The standard normal quantiles at (i + 0.5) / 4096, i = 0..4095 (16 KB, stays in L1).
/// Sampling interpolates linearly between neighbours at a uniform position, which draws from
/// N(0, 1) truncated at +-3.5 sigma (sigma 0.998) for two loads instead of Box-Muller's
/// log/sqrt/sin, keeping per-pixel depth noise cheap.
inline const float* normalQuantiles() {
  static const std::vector<float> table = [] {
    std::vector<float> q(4096);
    for (int i = 0; i < 4096; ++i) {
      const double p = (i + 0.5) / 4096.0;
      double lo = -6.0, hi = 6.0;  // bisection on Phi(x) = erfc(-x / sqrt 2) / 2
      for (int k = 0; k < 48; ++k) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p ? lo : hi) = mid;
      }
      q[static_cast<std::size_t>(i)] = static_cast<float>(0.5 * (lo + hi));
    }
    return q;
  }();
  return table.data();
}

/// Standard normal samples from a SplitMix64 stream keyed by (seed, stream, counter); four samples
/// per 64-bit draw via normalQuantiles().
class GaussianSource {
 public:
  GaussianSource(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter)
      : state_(mix64(mix64(seed ^ 0x5851f42d4c957f2dull) ^ mix64(mix64(stream) + counter))),
        table_(normalQuantiles()) {}

  float next() {
    if (left_ == 0) {
      bits_ = nextBits();
      left_ = 4;
    }
    --left_;
    // A uniform position in [0, 4095) from 16 bits: bin index and fraction.
    const float t = static_cast<float>(bits_ & 0xffffu) * (4095.0f / 65536.0f);
    bits_ >>= 16;
    const int i = static_cast<int>(t);
    return table_[i] + (t - static_cast<float>(i)) * (table_[i + 1] - table_[i]);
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
  const float* table_;
  std::uint64_t bits_ = 0;
  int left_ = 0;
};

}  // namespace evb::sim
