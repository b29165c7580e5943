// The lockstep form of the sensor model's per-sample noise and ADC (sensor_sample.hpp). Every loop
// over the kLanes lanes below is branch-free, so that the compiler turns it into vector code (this
// file is compiled with -fno-math-errno: sqrt and floor as plain instructions, sim/CMakeLists.txt).
#include "sensor_sample.hpp"

#include <algorithm>

namespace tofpipe::sim::detail {

SampleParams sample_params(double conversion_gain_e_per_dn, double black_level_dn,
                           double full_well_electrons, double read_noise_electrons, bool shot_noise,
                           std::uint16_t max_dn) noexcept {
  SampleParams p;
  p.inv_gain = 1.0 / conversion_gain_e_per_dn;
  p.black = black_level_dn;
  p.full_well = full_well_electrons;
  p.read_noise = read_noise_electrons;
  p.read_variance = read_noise_electrons * read_noise_electrons;
  p.max_dn = max_dn;
  p.shot = shot_noise;
  p.fused = shot_noise && read_noise_electrons >= kFuseReadNoiseAbove;
  return p;
}

namespace {

constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
  return (x << k) | (x >> (64 - k));
}

}  // namespace

std::uint32_t sample_lanes(const float* mu, std::size_t count, unsigned active,
                           const SampleParams& p, LaneStreams& rng, std::uint16_t* dn) noexcept {
  active = std::min(active, kLanes);
  std::uint32_t saturated = 0;
  // Per step (one pixel of every lane):
  alignas(64) double mean[kLanes];
  alignas(64) std::uint64_t fast[kLanes];  // all ones: the fused normal path (vector code)
  alignas(64) std::int32_t hz[kLanes];     // the Ziggurat's first draw: value bits
  alignas(64) std::uint32_t iz[kLanes];    // and layer
  alignas(64) std::uint32_t accept[kLanes];
  alignas(64) float z[kLanes];  // N(0, 1) where fast
  alignas(64) std::uint16_t scalar_dn[kLanes];
  alignas(64) std::uint32_t scalar_clipped[kLanes];
  alignas(64) std::uint64_t lane_on[kLanes];
  for (unsigned j = 0; j < kLanes; ++j) lane_on[j] = j < active ? ~0ull : 0ull;
  const std::uint64_t fused = p.fused ? ~0ull : 0ull;

  for (std::size_t i = 0; i < count; ++i) {
    const float* m = mu + i * kLanes;
    std::uint16_t* out = dn + i * kLanes;
    for (unsigned j = 0; j < kLanes; ++j) {
      double v = m[j];
      v = v > 0.0 ? v : 0.0;  // clamp_mean: NaN and negatives read 0
      v = v > kMaxElectrons ? kMaxElectrons : v;
      mean[j] = v;
      fast[j] = (v >= kPoissonExactBelow ? ~0ull : 0ull) & fused & lane_on[j];
    }
    // xoshiro256++ step of the fast lanes (the others keep their state for the scalar code),
    // then the Ziggurat's fast path: standard_normal() of noise.hpp, lane by lane.
    for (unsigned j = 0; j < kLanes; ++j) {
      const std::uint64_t s0 = rng.s[0][j], s1 = rng.s[1][j], s2 = rng.s[2][j], s3 = rng.s[3][j];
      const std::uint64_t r = rotl(s0 + s3, 23) + s0;
      const std::uint64_t t = s1 << 17;
      std::uint64_t n2 = s2 ^ s0;
      std::uint64_t n3 = s3 ^ s1;
      const std::uint64_t n1 = s1 ^ n2;
      const std::uint64_t n0 = s0 ^ n3;
      n2 ^= t;
      n3 = rotl(n3, 45);
      const std::uint64_t f = fast[j];
      rng.s[0][j] = (n0 & f) | (s0 & ~f);
      rng.s[1][j] = (n1 & f) | (s1 & ~f);
      rng.s[2][j] = (n2 & f) | (s2 & ~f);
      rng.s[3][j] = (n3 & f) | (s3 & ~f);
      const auto h = std::int32_t(std::uint32_t(r >> 32));
      const std::uint32_t layer = std::uint32_t(r) & 127u;
      const std::uint32_t magnitude = h < 0 ? std::uint32_t(-(std::int64_t(h))) : std::uint32_t(h);
      hz[j] = h;
      iz[j] = layer;
      accept[j] = magnitude < kZiggurat.k[layer] ? 1u : 0u;
      z[j] = float(h) * kZiggurat.w[layer];
    }
    std::uint32_t scalar = 0;  // lanes that need scalar code at this pixel
    for (unsigned j = 0; j < kLanes; ++j)
      scalar |= std::uint32_t(fast[j] ? accept[j] ^ 1u : lane_on[j] & 1u) << j;
    if (scalar != 0) {
      for (unsigned j = 0; j < active; ++j) {
        if (!(scalar >> j & 1u)) continue;
        Xoshiro256pp lane = rng.get(j);
        if (fast[j]) {
          z[j] = normal_slow(lane, hz[j], iz[j]);  // the first draw is already consumed
        } else {
          scalar_clipped[j] = sample(mean[j], p, lane, scalar_dn[j]) ? 1u : 0u;
        }
        rng.set(j, lane);
      }
    }
    // The fused path's DN (sample()'s first branch) for every lane, kept where the lane is fast;
    // then the scalar lanes' results.
    alignas(64) std::int32_t vector_dn[kLanes];
    alignas(64) std::uint32_t vector_clipped[kLanes];
    for (unsigned j = 0; j < kLanes; ++j) {
      const double e = mul_add(std::sqrt(mean[j] + p.read_variance), double(z[j]), mean[j]);
      double d = std::floor(mul_add(e, p.inv_gain, p.black) + 0.5);
      const bool clipped = e >= p.full_well || !(d < p.max_dn);
      d = d < 0.0 ? 0.0 : d;
      d = clipped ? p.max_dn : d;
      vector_dn[j] = std::int32_t(d);
      vector_clipped[j] = clipped ? 1u : 0u;
    }
    for (unsigned j = 0; j < kLanes; ++j) {
      const bool f = fast[j] != 0;
      const bool s = (scalar >> j & 1u) != 0;
      if (f) {
        out[j] = std::uint16_t(vector_dn[j]);
        saturated += vector_clipped[j];
      } else if (s) {
        out[j] = scalar_dn[j];
        saturated += scalar_clipped[j];
      }
    }
  }
  return saturated;
}

}  // namespace tofpipe::sim::detail
