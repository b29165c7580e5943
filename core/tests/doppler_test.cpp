// Doppler math (seed 002 Eqs. 6–8): the exact finite-exposure ratio, checked against fine
// time-step integration of the actual sensor products over the exposure (sum-frequency and
// ambient terms included), for v up to ±99 m/s (seed 002 Fig. 9, bullet at ~99 m/s).
#include "tofpipe/core/doppler.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "allocation_counter.hpp"

namespace tofpipe::core {
namespace {

constexpr double kPi = std::numbers::pi;

struct Scene {
  double velocity_mps = 0;  // > 0 approaching
  double range_m = 5.0;     // at t = 0
  double alpha = 1.0;       // amplitude of the modulated return
  double ambient = 0.7;     // β: ambient + DC, must integrate away
};

// ∫₀ᵀ cos(2π f_ref t + ψ)·s(t) dt by the midpoint rule, s(t) = α cos(2π f_g (t − 2d(t)/c)) + β,
// d(t) = d₀ − v t (so the return really arrives at f_g(1 + 2v/c)). samples_per_cycle of f_ref.
double integrate_product(const Scene& scene, double f_g, double f_ref, double psi, double exposure,
                         int samples_per_cycle = 16) {
  const auto n = static_cast<long>(std::ceil(f_ref * exposure * samples_per_cycle));
  const double h = exposure / double(n);
  double acc = 0;
  for (long i = 0; i < n; ++i) {
    const double t = (double(i) + 0.5) * h;
    const double d = scene.range_m - scene.velocity_mps * t;
    const double s =
        scene.alpha * std::cos(2 * kPi * f_g * (t - 2 * d / kSpeedOfLight)) + scene.ambient;
    acc += std::cos(2 * kPi * f_ref * t + psi) * s;
  }
  return acc * h;
}

struct Measured {
  double het0, hom0, het90, hom90;
};
Measured measure(const Scene& scene, const DopplerEstimator& est) {
  const double f_g = est.config().illumination_frequency_hz, f_f = est.sensor_frequency_hz();
  const double T = est.config().exposure_s;
  return {integrate_product(scene, f_g, f_f, 0, T), integrate_product(scene, f_g, f_g, 0, T),
          integrate_product(scene, f_g, f_f, kPi / 2, T),
          integrate_product(scene, f_g, f_g, kPi / 2, T)};
}

DopplerConfig paper_config() {
  // f_g = 30 MHz, T = 1.97 ms: f_g·T = 59 100 cycles, k = 1 → f_f = f_g + 507.6 Hz.
  return {.illumination_frequency_hz = 30e6, .exposure_s = 1.97e-3, .offset_cycles = 1};
}

TEST(Orthogonality, NearestFrequencyAndPairCheck) {
  EXPECT_DOUBLE_EQ(nearest_orthogonal_frequency(1.97e-3, 30e6), 30e6);
  const double f = nearest_orthogonal_frequency(1.97e-3, 30.0001e6);
  EXPECT_NEAR(f * 1.97e-3, std::round(f * 1.97e-3), 1e-6);
  EXPECT_LT(std::fabs(f - 30.0001e6), 0.5 / 1.97e-3 + 1e-6);
  EXPECT_EQ(nearest_orthogonal_frequency(-1.0, 30e6), 0.0);

  const double f_f = orthogonal_partner_frequency(30e6, 1.97e-3, 1);
  EXPECT_NEAR(f_f - 30e6, 1.0 / 1.97e-3, 1e-6);
  const auto ok = check_orthogonal_pair(f_f, 30e6, 1.97e-3);
  EXPECT_TRUE(ok.orthogonal);
  EXPECT_EQ(ok.k, 1);
  const auto off = check_orthogonal_pair(30e6 + 300.0, 30e6, 1.97e-3);  // 0.59 cycles
  EXPECT_FALSE(off.orthogonal);
  EXPECT_FALSE(check_orthogonal_pair(30e6, 30e6, 1.97e-3).orthogonal);  // k = 0: homodyne
}

TEST(ClosedForm, ExactRatioRoundTripAndSmallShiftLimit) {
  const double T = 1.97e-3;
  for (std::int64_t k : {1, 2, -3}) {
    for (double x = -0.95; x < 0.95; x += 0.05) {
      const double shift = x / T;
      const double r = doppler_ratio_exact(shift, T, k);
      EXPECT_NEAR(doppler_shift_from_ratio_exact(r, T, k), shift, 1e-9 * (1 + std::fabs(shift)));
      // Small-shift Eq. 8: r ≈ −x/k to first order.
      if (std::fabs(x) < 0.011) {
        EXPECT_NEAR(doppler_shift_from_ratio_small(r, T, k), shift, 0.02 * std::fabs(shift) + 1e-9);
      }
    }
  }
  EXPECT_NEAR(unambiguous_velocity(30e6, 1.97e-3), kSpeedOfLight / (2 * 30e6 * 1.97e-3), 1e-9);
  EXPECT_TRUE(std::isfinite(doppler_ratio_exact(1.0 / T, T, 1)));  // the pole
  EXPECT_TRUE(std::isfinite(doppler_shift_from_ratio_exact(1.0, T, 1)));
}

TEST(Doppler, DepthPhaseCancelsInTheIntegratedRatio) {
  // The ratio must not depend on the depth: same v, different ranges.
  const DopplerEstimator est(paper_config());
  double first = 0;
  for (double d : {1.0, 2.3, 4.1, 6.6}) {
    const Scene scene{.velocity_mps = 60.0, .range_m = d};
    const Measured m = measure(scene, est);
    if (std::fabs(m.hom0) < 1e-5) continue;  // cos of the depth phase ≈ 0 at this depth
    const double r = m.het0 / m.hom0;
    if (first == 0) first = r;
    EXPECT_NEAR(r, first, 2e-5 * std::fabs(first));
  }
  EXPECT_NE(first, 0.0);
}

TEST(Doppler, RecoversVelocityUpTo99MetresPerSecond) {
  const DopplerEstimator est(paper_config());
  for (double v : {-99.0, -70.0, -30.0, -5.0, -0.5, 0.0, 0.5, 5.0, 30.0, 70.0, 99.0}) {
    const Scene scene{.velocity_mps = v, .range_m = 2.0};  // depth phase 2.51 rad: cos ≈ −0.81
    const Measured m = measure(scene, est);
    const auto exact = est.estimate<double>(m.het0, m.hom0);
    ASSERT_EQ(exact.status, PixelStatus::ok) << "v = " << v;
    EXPECT_NEAR(exact.velocity, v, 0.02) << "v = " << v;
    const auto pair = est.estimate_pair<double>(m.het0, m.hom0, m.het90, m.hom90);
    ASSERT_EQ(pair.status, PixelStatus::ok);
    EXPECT_NEAR(pair.velocity, v, 0.02) << "v = " << v;
    const auto as_float =
        est.estimate_pair<float>(float(m.het0), float(m.hom0), float(m.het90), float(m.hom90));
    EXPECT_NEAR(as_float.velocity, v, 0.05) << "v = " << v;
    if (std::fabs(v) >= 99.0) {
      // Small shift: Δf ≈ −k r/T = x/(T(1 − x)) for k = 1, i.e. v/(1 − v/bound): 3.9 % off.
      const auto small = est.estimate_small_shift<double>(m.het0, m.hom0);
      EXPECT_GT(std::fabs(small.velocity - v), 2.0);
      EXPECT_NEAR(small.velocity, v / (1 - v / est.velocity_bound_mps()), 0.1);
    }
  }
}

TEST(Doppler, PaperCyclesPerExposureWithK2) {
  // 45 000 cycles per exposure at 30 MHz → T = 1.5 ms; k = 2.
  const DopplerEstimator est(
      {.illumination_frequency_hz = 30e6, .exposure_s = 45000.0 / 30e6, .offset_cycles = 2});
  for (double v : {-99.0, 42.0, 99.0}) {
    const Measured m = measure({.velocity_mps = v, .range_m = 3.3}, est);
    const auto pair = est.estimate_pair<double>(m.het0, m.hom0, m.het90, m.hom90);
    ASSERT_EQ(pair.status, PixelStatus::ok);
    EXPECT_NEAR(pair.velocity, v, 0.02);
  }
}

TEST(Doppler, QuadraturePairRescuesDepthPhaseAt90Degrees) {
  const DopplerEstimator est(paper_config());
  // E₀ ∝ cos(θ − πx): choose the depth phase θ = 4π f_g d/c = π/2 + πx so that the ψ = 0
  // homodyne (and heterodyne) vanish; only the ψ = 90° pair carries the signal.
  const double x = doppler_shift_hz(80.0, 30e6) * 1.97e-3;
  const double d = (kPi / 2 + kPi * x) * kSpeedOfLight / (4 * kPi * 30e6);
  const Measured m = measure({.velocity_mps = 80.0, .range_m = d}, est);
  EXPECT_LT(std::fabs(m.hom0), 0.01 * std::fabs(m.hom90));
  EXPECT_LT(std::fabs(m.het0), 0.01 * std::fabs(m.het90));
  const auto pair = est.estimate_pair<double>(m.het0, m.hom0, m.het90, m.hom90);
  ASSERT_EQ(pair.status, PixelStatus::ok);
  EXPECT_NEAR(pair.velocity, 80.0, 0.02);
}

TEST(Doppler, BeyondTheBoundIsAmbiguousAndBounded) {
  const DopplerEstimator est(paper_config());
  const double bound = est.velocity_bound_mps();  // 2537 m/s
  EXPECT_NEAR(bound, 2536.3, 0.1);
  for (double v : {1.18 * bound, -1.18 * bound, 1.6 * bound}) {
    const Measured m = measure({.velocity_mps = v, .range_m = 1.2}, est);
    const auto pair = est.estimate_pair<double>(m.het0, m.hom0, m.het90, m.hom90);
    EXPECT_EQ(pair.status, PixelStatus::ambiguous) << "v = " << v;
    EXPECT_LE(std::fabs(pair.velocity), bound * (1 + 1e-12));
    EXPECT_TRUE(std::isfinite(pair.sigma_velocity));
  }
  // Inside (with a margin config) still ok at 0.8 of the bound.
  const Measured inside = measure({.velocity_mps = 0.8 * bound, .range_m = 1.2}, est);
  const auto r = est.estimate_pair<double>(inside.het0, inside.hom0, inside.het90, inside.hom90);
  EXPECT_EQ(r.status, PixelStatus::ok);
  EXPECT_NEAR(r.velocity, 0.8 * bound, 0.5);
}

TEST(Doppler, ZeroSignalNanAndHugeInputs) {
  const DopplerEstimator est(paper_config());
  const auto zero = est.estimate<float>(0.3f, 0.0f);
  EXPECT_EQ(zero.status, PixelStatus::no_signal);
  EXPECT_EQ(zero.velocity, 0.0f);
  EXPECT_EQ(est.estimate_pair<float>(0, 0, 0, 0).status, PixelStatus::no_signal);
  EXPECT_EQ(est.estimate<float>(std::numeric_limits<float>::quiet_NaN(), 1.0f).status,
            PixelStatus::invalid_measurement);
  const float big = std::numeric_limits<float>::max();
  for (const auto& e : {est.estimate<float>(big, 1e-30f), est.estimate<float>(big, -big),
                        est.estimate_pair<float>(big, big, -big, big),
                        est.estimate_pair<float>(big, 1e-38f, big, 0.0f)}) {
    EXPECT_TRUE(std::isfinite(e.velocity) && std::isfinite(e.sigma_velocity) &&
                std::isfinite(e.ratio));
  }
  const DopplerEstimator floor(
      {.illumination_frequency_hz = 30e6, .exposure_s = 1.97e-3, .min_homodyne = 1e-3});
  EXPECT_EQ(floor.estimate<float>(1e-4f, 5e-4f).status, PixelStatus::no_signal);
}

TEST(Doppler, NoisePropagationMatchesMonteCarlo) {
  DopplerConfig config = paper_config();
  const Scene scene{.velocity_mps = 50.0, .range_m = 2.0};
  const DopplerEstimator clean(config);
  const Measured m = measure(scene, clean);
  const double sigma = 0.01 * std::hypot(m.hom0, m.hom90);
  config.sigma_homodyne = sigma;
  config.sigma_heterodyne = sigma;
  const DopplerEstimator est(config);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, sigma);
  double sum = 0, sum2 = 0, predicted = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto e = est.estimate_pair<double>(m.het0 + noise(rng), m.hom0 + noise(rng),
                                             m.het90 + noise(rng), m.hom90 + noise(rng));
    sum += e.velocity;
    sum2 += e.velocity * e.velocity;
    predicted += e.sigma_velocity;
  }
  const double mean = sum / n, stddev = std::sqrt(sum2 / n - mean * mean);
  predicted /= n;
  EXPECT_NEAR(stddev, predicted, 0.05 * predicted);
  EXPECT_NEAR(mean, 50.0, 3 * stddev / std::sqrt(double(n)) + 0.05);
  // Single pair: σ_r² = (σ_H² + r²σ_E²)/E².
  const auto single = est.estimate<double>(m.het0, m.hom0);
  const double r = m.het0 / m.hom0;
  const double sigma_r = std::sqrt(sigma * sigma * (1 + r * r)) / std::fabs(m.hom0);
  const double dv_dr = std::fabs(1.0 / ((r - 1) * (r - 1) * config.exposure_s)) * kSpeedOfLight /
                       (2 * config.illumination_frequency_hz);
  EXPECT_NEAR(single.sigma_velocity, sigma_r * dv_dr, 1e-6 * sigma_r * dv_dr);
}

TEST(Doppler, CalibrationTableReplacesTheClosedForm) {
  // A harmonic-distorted system: measured r = r_exact + r_exact² (monotone on the sweep).
  const DopplerConfig config = paper_config();
  const double T = config.exposure_s;
  const auto distorted = [&](double shift) {
    const double r = doppler_ratio_exact(shift, T, 1);
    return r + r * r;
  };
  std::vector<double> ratios, shifts;
  for (double x = -0.3; x <= 0.3 + 1e-12; x += 0.001) {  // sweep of the light source frequency
    shifts.push_back(x / T);
    ratios.push_back(distorted(x / T));
  }
  const DopplerEstimator calibrated(config, DopplerCalibration(ratios, shifts));
  const DopplerEstimator uncalibrated(config);
  for (double v : {-99.0, -20.0, 35.0, 99.0}) {
    const double shift = doppler_shift_hz(v, config.illumination_frequency_hz);
    const double r = distorted(shift);
    const auto good = calibrated.estimate<double>(r, 1.0);
    EXPECT_EQ(good.status, PixelStatus::ok);
    EXPECT_NEAR(good.velocity, v, 0.01);
    EXPECT_GT(std::fabs(uncalibrated.estimate<double>(r, 1.0).velocity - v), 0.05);
  }
  // Outside the sweep → ambiguous, bounded by the table's end.
  const auto outside = calibrated.estimate<double>(distorted(-0.4 / T), 1.0);
  EXPECT_EQ(outside.status, PixelStatus::ambiguous);
  EXPECT_NEAR(outside.doppler_shift, -0.3 / T, 1e-6);

  const std::vector<double> bumpy = {0.0, 0.1, 0.05}, three = {0.0, 1.0, 2.0};
  EXPECT_THROW(DopplerCalibration(bumpy, three), std::invalid_argument);
  EXPECT_THROW(DopplerCalibration(three, std::vector<double>{0.0, 1.0}), std::invalid_argument);
}

TEST(Doppler, SetupValidation) {
  EXPECT_THROW(DopplerEstimator(
                   {.illumination_frequency_hz = 30e6, .exposure_s = 1.97e-3, .offset_cycles = 0}),
               std::invalid_argument);
  // 30.0001 MHz · 1.97 ms = 59 100.197 cycles: not orthogonal (Eq. 6).
  EXPECT_THROW(DopplerEstimator({.illumination_frequency_hz = 30.0001e6, .exposure_s = 1.97e-3}),
               std::invalid_argument);
  EXPECT_THROW(
      DopplerEstimator(
          {.illumination_frequency_hz = 30e6, .exposure_s = 1.97e-3, .max_shift_cycles = 1.5}),
      std::invalid_argument);
  EXPECT_THROW(DopplerEstimator({.illumination_frequency_hz = 30e6, .exposure_s = -1.0}),
               std::invalid_argument);
}

TEST(Doppler, EstimatesDoNotAllocate) {
  std::vector<double> ratios, shifts;
  for (int i = 0; i <= 100; ++i) {
    shifts.push_back((i - 50) * 2.0);
    ratios.push_back(doppler_ratio_exact(shifts.back(), 1.97e-3, 1));
  }
  const DopplerEstimator calibrated(paper_config(), DopplerCalibration(ratios, shifts));
  const DopplerEstimator est(paper_config());
  std::vector<float> h(64, 0.01f), e(64, 1.0f), v(64), s(64);
  std::vector<std::uint8_t> st(64);
  g_allocations = 0;
  g_count_allocations = true;
  float sink = est.estimate<float>(0.01f, 1.0f).velocity;
  sink += est.estimate_pair<double>(0.01, 1.0, 0.02, 0.5).velocity;
  sink += calibrated.estimate<double>(0.01, 1.0).velocity;
  const bool ran = est.estimate_pair_batch(h, e, h, e, v, s, st);
  g_count_allocations = false;
  EXPECT_TRUE(ran);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(Doppler, BatchEqualsPerPixel) {
  const DopplerEstimator est(paper_config());
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const std::size_t n = 257;
  std::vector<float> het0(n), hom0(n), het90(n), hom90(n), vel(n), sig(n);
  std::vector<std::uint8_t> st(n);
  for (std::size_t i = 0; i < n; ++i) {
    het0[i] = 0.01f * u(rng);
    hom0[i] = u(rng);
    het90[i] = 0.01f * u(rng);
    hom90[i] = u(rng);
  }
  hom0[3] = 0.0f;
  ASSERT_TRUE(est.estimate_batch(het0, hom0, vel, sig, st));
  for (std::size_t i = 0; i < n; ++i) {
    const auto e = est.estimate<float>(het0[i], hom0[i]);
    EXPECT_EQ(vel[i], e.velocity);
    EXPECT_EQ(st[i], static_cast<std::uint8_t>(e.status));
  }
  EXPECT_EQ(st[3], static_cast<std::uint8_t>(PixelStatus::no_signal));
  ASSERT_TRUE(est.estimate_pair_batch(het0, hom0, het90, hom90, vel, sig, st));
  for (std::size_t i = 0; i < n; ++i) {
    const auto e = est.estimate_pair<float>(het0[i], hom0[i], het90[i], hom90[i]);
    EXPECT_EQ(vel[i], e.velocity);
    EXPECT_EQ(sig[i], e.sigma_velocity);
  }
  EXPECT_FALSE(est.estimate_batch(het0, std::span<const float>(hom0).first(3), vel, sig, st));
}

}  // namespace
}  // namespace tofpipe::core
