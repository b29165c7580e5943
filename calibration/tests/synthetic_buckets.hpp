// Test support: ideal raw buckets from a known per-pixel impulse response h (Dirac returns at
// optical path lengths), ambient and per-pixel complex gains of the modulation chain, through the
// bucket model of core/baselines.hpp:
//    i_q = a + ½·Re(g_j·b_j·e^{iψ_q}),  b_j = Σ_k w_k·exp(i·2π·f_q·L_k/c)
// (unmodulated b_0 quads: on = a + |g_0|·Σ_k w_k, off = a), rounded to integers [DN] and clipped
// at the ADC maximum. A take's synchronisation glitch is a time slip δ: phase 2π·f_q·δ at quad q.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "tofpipe/calibration/moment_plan.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/msgs/raw_frame.hpp"

namespace tofpipe::calibration::testing {

using Cd = std::complex<double>;
inline constexpr double kQuarter = std::numbers::pi / 2;

struct Return {
  double path_m = 0;  ///< optical path length [m]
  double weight = 0;  ///< [DN of b]
};

struct SyntheticScene {
  std::uint32_t width = 0, height = 0;
  std::vector<std::vector<Return>> returns;  ///< per pixel
  std::vector<double> ambient;               ///< per pixel [DN]
  std::vector<std::array<Cd, 9>> gain;       ///< per pixel, per frequency_index

  SyntheticScene(std::uint32_t w, std::uint32_t h)
      : width(w),
        height(h),
        returns(std::size_t(w) * h),
        ambient(std::size_t(w) * h, 0.0),
        gain(std::size_t(w) * h) {
    for (auto& g : gain) g.fill(Cd(1.0, 0.0));
  }
  std::size_t pixels() const { return std::size_t(width) * height; }

  /// Per-pixel fixed pattern: phase offsets uniform in ±max_phase [rad], gains in [lo, hi].
  void random_gains(std::uint64_t seed, double max_phase = 0.5, double lo = 0.7, double hi = 1.3) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> phase(-max_phase, max_phase), magnitude(lo, hi);
    for (auto& g : gain)
      for (auto& c : g) c = std::polar(magnitude(rng), phase(rng));
  }
  /// Ideal moment b_j at frequency f [Hz] of pixel p (no gains).
  Cd moment(std::size_t p, double frequency_hz) const {
    Cd b = 0;
    for (const auto& r : returns[p])
      b += r.weight * std::polar(1.0, core::kTwoPi * frequency_hz * r.path_m / core::kSpeedOfLight);
    return b;
  }
};

inline msgs::QuadSettings quad(double frequency_hz, double phase_rad, std::uint32_t index,
                               float amplitude = 1.0f, double sensor_hz = -1) {
  msgs::QuadSettings q{};
  q.light_frequency_hz = frequency_hz;
  q.sensor_frequency_hz = sensor_hz < 0 ? frequency_hz : sensor_hz;
  q.phase_rad = phase_rad;
  q.amplitude = amplitude;
  q.exposure_s = 1e-3f;
  q.frequency_index = index;
  q.phase_scheme = 2;  // arccos, n = 8 (combined in the exposure; seed 000 Eq. 3)
  q.phase_steps = 8;
  return q;
}

/// The sim's default plan shape (sim/capture_plan.hpp): b_0 quads, then 4 quads per harmonic at
/// ψ = 0, 90°, 180°, 270° (or at `phases` if given).
inline std::vector<msgs::QuadSettings> make_plan(std::uint32_t m, double base_hz,
                                                 ZerothMoment zeroth, double zeroth_hz = 0.9e6,
                                                 std::vector<double> phases = {}) {
  if (phases.empty()) phases = {0.0, kQuarter, 2 * kQuarter, 3 * kQuarter};
  std::vector<msgs::QuadSettings> plan;
  if (zeroth == ZerothMoment::low_frequency)
    for (double psi : phases) plan.push_back(quad(zeroth_hz, psi, 0));
  if (zeroth == ZerothMoment::unmodulated) {
    plan.push_back(quad(0.0, 0.0, 0, 1.0f, 0.0));
    plan.push_back(quad(0.0, 0.0, 0, 0.0f, 0.0));
  }
  for (std::uint32_t j = 1; j <= m; ++j)
    for (double psi : phases) plan.push_back(quad(j * base_hz, psi, j));
  return plan;
}

/// Fills raw with the scene's buckets for `quads`; slip_s is the take's glitch delay [s].
inline void render(const SyntheticScene& scene, const std::vector<msgs::QuadSettings>& quads,
                   msgs::RawFrame& raw, double slip_s = 0, std::uint32_t adc_max = 65535) {
  raw.width = scene.width;
  raw.height = scene.height;
  raw.quad_count = std::uint32_t(quads.size());
  raw.saturation_level = adc_max;
  std::copy(quads.begin(), quads.end(), raw.quads.begin());
  const std::size_t n = scene.pixels();
  for (std::size_t q = 0; q < quads.size(); ++q) {
    const auto& s = quads[q];
    const std::uint32_t j = std::min<std::uint32_t>(s.frequency_index, 8);
    for (std::size_t p = 0; p < n; ++p) {
      double value = scene.ambient[p];
      if (s.light_frequency_hz == 0) {
        if (s.amplitude > 0) value += std::abs(scene.gain[p][0]) * scene.moment(p, 0.0).real();
      } else if (s.sensor_frequency_hz != s.light_frequency_hz) {
        value += 0.25 * std::abs(scene.moment(p, s.light_frequency_hz));  // heterodyne: anything
      } else {
        const Cd slip = std::polar(1.0, core::kTwoPi * s.light_frequency_hz * slip_s);
        const Cd b = scene.gain[p][j] * scene.moment(p, s.light_frequency_hz) * slip;
        value += 0.5 * (b * std::polar(1.0, s.phase_rad)).real();
      }
      raw.quad_images[q * n + p] =
          std::uint16_t(std::clamp(std::round(value), 0.0, double(adc_max)));
    }
  }
}

inline std::unique_ptr<msgs::RawFrame> make_raw() {
  return std::make_unique<msgs::RawFrame>();
}

}  // namespace tofpipe::calibration::testing
