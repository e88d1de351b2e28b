// The seeded random number generator every random choice in simslam uses.
// Own arithmetic (xoshiro256** seeded by splitmix64, Box-Muller normals) so
// the same seed yields the same numbers with any standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace simslam {

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (uint64_t& s : s_) s = SplitMix64(&x);
  }

  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi], both inclusive, by multiply-shift (its
  // 2^-64 bias is invisible here). The span is computed unsigned so ranges
  // wider than INT64_MAX are defined behaviour.
  int64_t UniformInt(int64_t lo, int64_t hi) {
    __extension__ using Uint128 = unsigned __int128;
    const Uint128 span = static_cast<Uint128>(static_cast<uint64_t>(hi) - static_cast<uint64_t>(lo)) + 1;
    return static_cast<int64_t>(static_cast<uint64_t>(lo) +
                                static_cast<uint64_t>((static_cast<Uint128>(NextU64()) * span) >> 64));
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  double Normal(double mean = 0.0, double stddev = 1.0) {
    if (has_spare_) {
      has_spare_ = false;
      return mean + stddev * spare_;
    }
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return mean + stddev * r * std::cos(2.0 * std::numbers::pi * u2);
  }
  // An independent generator for sub-task `stream` (a room, a frame, a
  // shard), so results do not depend on the order tasks run in.
  Rng Fork(uint64_t stream) const {
    uint64_t x = s_[0] ^ (stream * 0x9E3779B97F4A7C15ull) ^ Rotl(s_[2], 23);
    return Rng(SplitMix64(&x));
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix64(uint64_t* x) {
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace simslam
