// Fast deterministic random numbers for the sensor model's noise (internal to tofpipe::sim).
//   * splitmix64 (Steele, Lea, Flood 2014) to hash (seed, camera, frame, quad, row) into a state;
//   * xoshiro256++ (Blackman, Vigna 2019) as the per-row generator;
//   * Gaussian by the Ziggurat method (Marsaglia, Tsang 2000, 128 layers) with the layer index
//     from bits independent of the value (Doornik 2005's fix of the original's correlation);
//   * Poisson: exact inversion (sequential search) below kPoissonExactBelow, else the normal
//     approximation with continuity correction, K = ⌊μ + σz + ½⌋ with σ² = μ − 1/12 (Sheppard's
//     correction: the rounding adds 1/12, so Var K = μ and E K = μ to O(e^{−2π²μ})).
// No std::*_distribution: their output is implementation-defined and slow.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace tofpipe::sim::detail {

inline constexpr double kPoissonExactBelow = 30.0;  ///< [e] mean below which inversion is used

constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Hash of a key sequence (order matters): h = splitmix64(h ^ splitmix64(part)) per part.
constexpr std::uint64_t hash_key(std::initializer_list<std::uint64_t> parts) noexcept {
  std::uint64_t h = 0x6A09E667F3BCC909ull;
  for (std::uint64_t p : parts) h = splitmix64(h ^ splitmix64(p));
  return h;
}

class Xoshiro256pp {
 public:
  explicit Xoshiro256pp(std::uint64_t seed) noexcept {
    for (auto& s : state_) {
      seed += 0x9E3779B97F4A7C15ull;
      s = splitmix64(seed);
    }
  }
  std::uint64_t operator()() noexcept {
    const std::uint64_t result = rotl(state_[0] + state_[3], 23) + state_[0];
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  /// Uniform in (0, 1) (never 0 or 1: safe for log).
  double uniform() noexcept { return (double((*this)() >> 11) + 0.5) * 0x1.0p-53; }

  /// The raw state, so that lane-parallel code (sensor_sample.hpp) can step several generators
  /// in lockstep and hand one back to the scalar code (the Ziggurat's slow path) and take it
  /// back: the sequence of each generator stays exactly the scalar one.
  using State = std::array<std::uint64_t, 4>;
  static Xoshiro256pp from_state(const State& state) noexcept {
    Xoshiro256pp rng;
    rng.state_ = state;
    return rng;
  }
  const State& state() const noexcept { return state_; }

 private:
  Xoshiro256pp() = default;
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << k) | (x >> (64 - k));
  }
  std::array<std::uint64_t, 4> state_{};
};

struct ZigguratTables {
  std::array<std::uint32_t, 128> k{};  ///< acceptance bounds on |hz|
  std::array<float, 128> w{};          ///< hz → x scale per layer
  std::array<float, 128> f{};          ///< e^{−x²/2} at the layer edges
};
extern const ZigguratTables kZiggurat;

/// Slow path of the Ziggurat (wedges and the tail beyond r = 3.4426), ~1.2 % of draws.
float normal_slow(Xoshiro256pp& rng, std::int32_t hz, std::uint32_t iz) noexcept;

/// Standard normal N(0, 1).
inline float standard_normal(Xoshiro256pp& rng) noexcept {
  const std::uint64_t r = rng();
  const auto hz = std::int32_t(std::uint32_t(r >> 32));
  const std::uint32_t iz = std::uint32_t(r) & 127u;
  const std::uint32_t magnitude = hz < 0 ? std::uint32_t(-(std::int64_t(hz))) : std::uint32_t(hz);
  if (magnitude < kZiggurat.k[iz]) return float(hz) * kZiggurat.w[iz];
  return normal_slow(rng, hz, iz);
}

/// Exact Poisson draw by inversion (mean < kPoissonExactBelow).
inline double poisson_inversion(double mean, Xoshiro256pp& rng) noexcept {
  const double u = rng.uniform();
  double p = std::exp(-mean);
  double cdf = p;
  int k = 0;
  // The bound only matters when u lies above the rounded CDF's limit (probability ~1e-15).
  while (u > cdf && k < 400) {
    ++k;
    p *= mean / k;
    cdf += p;
  }
  return k;
}

/// Poisson(mean) photo-electron count (see the file comment for the two regimes).
inline double poisson(double mean, Xoshiro256pp& rng) noexcept {
  if (!(mean > 0.0)) return 0.0;
  if (mean < kPoissonExactBelow) return poisson_inversion(mean, rng);
  const double k =
      std::floor(mean + std::sqrt(mean - 1.0 / 12.0) * double(standard_normal(rng)) + 0.5);
  return k < 0.0 ? 0.0 : k;
}

}  // namespace tofpipe::sim::detail
