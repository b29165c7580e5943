// One pixel·quad of the sensor model's noise and ADC (internal to tofpipe::sim): expected electrons
// in, DN out (docs/sim-sensor-model.md, "Noise"). Two forms with the same output, bit for bit:
//   * sample(): one draw of one (frame, quad, row) stream, the reference;
//   * sample_lanes(): kLanes streams stepped in lockstep, one pixel of each per step, so that the
//     generator, the Ziggurat's fast path and the ADC run as vector code (AVX-512 / AVX2 with
//     -march=native). Each lane draws exactly the numbers its stream would draw on its own: a
//     lane that needs the scalar code for a pixel (the Ziggurat's slow path, ~1.2 % of normals;
//     a mean below kPoissonExactBelow; no shot or little read noise) hands its generator state to
//     sample() / normal_slow() and takes it back. So frames do not depend on the lane layout.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "noise.hpp"

namespace tofpipe::sim::detail {

/// Expected electrons are capped here before noise (far above any full well; keeps the
/// arithmetic finite for absurd weights) [e].
inline constexpr double kMaxElectrons = 1e15;
/// Read noise [e] from which shot and read noise above kPoissonExactBelow are drawn as one normal.
inline constexpr double kFuseReadNoiseAbove = 1.0;
/// Streams per lockstep group: 8 × 64-bit generator states fill one 512-bit register.
inline constexpr unsigned kLanes = 8;

/// The sensor's noise and ADC constants (SensorSpec), in the form the inner loop uses.
struct SampleParams {
  double inv_gain = 1;       ///< 1 / conversion gain [DN/e]
  double black = 0;          ///< black level [DN]
  double full_well = 0;      ///< [e]
  double read_noise = 0;     ///< RMS [e]
  double read_variance = 0;  ///< read_noise² [e²]
  double max_dn = 0;         ///< 2^adc_bits − 1 [DN]
  bool shot = true;          ///< Poisson shot noise on
  bool fused = false;        ///< shot && read_noise ≥ kFuseReadNoiseAbove (see sample())
};

SampleParams sample_params(double conversion_gain_e_per_dn, double black_level_dn,
                           double full_well_electrons, double read_noise_electrons, bool shot_noise,
                           std::uint16_t max_dn) noexcept;

/// a·b + c, fused where the target has FMA. Written out (not left to the compiler's contraction)
/// so that the scalar and the lane code round identically whatever each loop compiles to.
inline double mul_add(double a, double b, double c) noexcept {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

/// The mean the noise is drawn around: NaN and negatives read 0, absurd means kMaxElectrons [e].
inline double clamp_mean(float mu) noexcept {
  double mean = mu;
  if (!(mean > 0.0)) mean = 0.0;                   // also catches NaN
  if (mean > kMaxElectrons) mean = kMaxElectrons;  // (reads saturated anyway)
  return mean;
}

/// One sample around `mean` (clamp_mean'ed) [e]: shot and read noise, full well, conversion gain,
/// black level, ADC rounding and clipping. Writes dn; returns whether it clipped (full well or
/// ADC maximum).
inline bool sample(double mean, const SampleParams& p, Xoshiro256pp& rng,
                   std::uint16_t& dn_out) noexcept {
  double e;  // electrons after shot and read noise
  bool clipped;
  if (p.fused && mean >= kPoissonExactBelow) {
    // Shot + read noise in one draw: N(μ, μ + σ_r²). The Poisson lattice the separate draws would
    // keep is smeared out by σ_r ≥ 1 e (its ripple ~e^{−2π²σ_r²} < 3e-9); the full well applies
    // to the sum (differs from the charge by ~σ_r).
    e = mul_add(std::sqrt(mean + p.read_variance), double(standard_normal(rng)), mean);
    clipped = e >= p.full_well;
  } else {
    const double electrons = p.shot ? poisson(mean, rng) : mean;
    clipped = electrons >= p.full_well;
    e = p.read_noise > 0 ? mul_add(p.read_noise, double(standard_normal(rng)), electrons)
                         : electrons;
  }
  double dn = p.max_dn;
  if (!clipped) {
    dn = std::floor(mul_add(e, p.inv_gain, p.black) + 0.5);
    if (!(dn < p.max_dn)) {  // also NaN: never cast a NaN to an integer
      dn = p.max_dn;
      clipped = true;
    }
    if (dn < 0) dn = 0;
  }
  dn_out = std::uint16_t(dn);
  return clipped;
}

/// kLanes generator states, structure of arrays (lane j's state is s[0..3][j]).
struct LaneStreams {
  alignas(64) std::uint64_t s[4][kLanes];
  void set(unsigned lane, const Xoshiro256pp& rng) noexcept {
    for (unsigned k = 0; k < 4; ++k) s[k][lane] = rng.state()[k];
  }
  Xoshiro256pp get(unsigned lane) const noexcept {
    return Xoshiro256pp::from_state({s[0][lane], s[1][lane], s[2][lane], s[3][lane]});
  }
};

/// `count` samples of each of the first `active` (1..kLanes) streams, lane-interleaved: lane j's
/// i-th mean is mu[i·kLanes + j] [e, before clamp_mean] and its DN goes to dn[i·kLanes + j].
/// Lanes ≥ active are not written and their generators do not move; their means are read and
/// ignored (keep them initialised, e.g. 0). Returns the clipped samples. The result equals
/// sample() applied to each lane's means in order with that lane's generator.
std::uint32_t sample_lanes(const float* mu, std::size_t count, unsigned active,
                           const SampleParams& p, LaneStreams& rng, std::uint16_t* dn) noexcept;

}  // namespace tofpipe::sim::detail
