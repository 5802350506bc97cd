#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace simip {

/// Seeded random numbers that are identical on every platform and compiler (the standard
/// distributions are not). SplitMix64 seeding, xoshiro256** generator.
class Rng {
 public:
  explicit Rng(uint64_t seed);

  uint64_t Next();
  /// Uniform in [0, 1).
  double Uniform();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [0, n); n > 0.
  uint64_t Below(uint64_t n);
  bool Chance(double p) { return Uniform() < p; }
  /// Standard normal (Box–Muller; one draw per call).
  double Gaussian();
  /// Fisher–Yates shuffle.
  template <typename T>
  void Shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[Below(i)]);
  }
  /// A child stream whose sequence depends only on this seed and `salt`.
  static uint64_t Derive(uint64_t seed, uint64_t salt);

 private:
  uint64_t s_[4];
};

}  // namespace simip
