// Baselines: four-bucket demodulation (seed 002 Eqs. 3–5), naive range, two-frequency
// unwrapping, closed-form two-Dirac fit (Godbaz et al. 2012 style, seed 000 Fig. 11).
#include "tofpipe/core/baselines.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace tofpipe::core {
namespace {

using Cd = Complex<double>;
using Cf = Complex<float>;

// Seed 002 Eq. 3: i_ψ = (α/2) cos(ψ − φ₀₀₂) + ambient, with the paper's φ₀₀₂ = −φ (ours).
FourBuckets<double> quad_from_paper_model(double alpha, double our_phase, double ambient) {
  const double paper_phase = -our_phase;
  const auto bucket = [&](double psi) {
    return 0.5 * alpha * std::cos(psi - paper_phase) + ambient;
  };
  return {bucket(0.0), bucket(std::numbers::pi / 2), bucket(std::numbers::pi),
          bucket(3 * std::numbers::pi / 2)};
}

TEST(FourBucket, DemodulationGivesMomentOfOurConvention) {
  for (double phase = 0.05; phase < kTwoPi; phase += 0.37) {
    const auto q = quad_from_paper_model(2.5, phase, 17.0);
    const Cd b = four_bucket_to_moment(q);
    EXPECT_NEAR(b.real(), 2.5 * std::cos(phase), 1e-12);
    EXPECT_NEAR(b.imag(), 2.5 * std::sin(phase), 1e-12);
    EXPECT_NEAR(four_bucket_phase(q), phase, 1e-12);
    // Eq. 5 is half the return weight.
    EXPECT_NEAR(four_bucket_amplitude(q), 1.25, 1e-12);
  }
}

TEST(FourBucket, Eq4AsWrittenAgreesInItsPrincipalBranch) {
  // Eq. 4 literally (atan of the ratio) is valid where i_0 − i_180 > 0, i.e. φ ∈ (−π/2, π/2).
  for (double phase = -1.5; phase < 1.5; phase += 0.1) {
    const auto q = quad_from_paper_model(1.0, phase, 3.0);
    const double eq4 = std::atan((q.i270 - q.i90) / (q.i0 - q.i180));
    EXPECT_NEAR(four_bucket_phase(q), wrap_phase(eq4), 1e-12);
  }
}

TEST(FourBucket, LinearMapHoldsForAMultipathResponse) {
  // Each bucket is ½∫h(φ)cos(φ + ψ)dφ; two Diracs: b must be their first moment.
  const double w[2] = {1.0, 0.3}, p[2] = {0.7, 2.9};
  FourBuckets<double> q;
  const double psi[4] = {0, std::numbers::pi / 2, std::numbers::pi, 3 * std::numbers::pi / 2};
  double* slot[4] = {&q.i0, &q.i90, &q.i180, &q.i270};
  for (int s = 0; s < 4; ++s)
    for (int k = 0; k < 2; ++k) *slot[s] += 0.5 * w[k] * std::cos(p[k] + psi[s]);
  const Cd b = four_bucket_to_moment(q);
  const Cd expected = std::polar(w[0], p[0]) + std::polar(w[1], p[1]);
  EXPECT_NEAR(std::abs(b - expected), 0.0, 1e-12);
}

TEST(FourBucket, BatchDemodulationMatchesPerPixel) {
  std::vector<float> i0, i90, i180, i270;
  for (int p = 0; p < 37; ++p) {
    const auto q = quad_from_paper_model(1.0 + p, 0.1 * p, 5.0);
    i0.push_back(float(q.i0));
    i90.push_back(float(q.i90));
    i180.push_back(float(q.i180));
    i270.push_back(float(q.i270));
  }
  std::vector<float> re(37), im(37);
  ASSERT_TRUE(four_bucket_to_moment_batch(i0, i90, i180, i270, re, im));
  for (int p = 0; p < 37; ++p) {
    const Cf b = four_bucket_to_moment(FourBuckets<float>{i0[p], i90[p], i180[p], i270[p]});
    EXPECT_EQ(re[p], b.real());
    EXPECT_EQ(im[p], b.imag());
    EXPECT_NEAR(std::arg(Cd(re[p], im[p])), std::remainder(0.1 * p, kTwoPi), 1e-5);
  }
  std::vector<float> short_im(3);
  EXPECT_FALSE(four_bucket_to_moment_batch(i0, i90, i180, i270, re, short_im));
}

TEST(NaiveRange, RangeFromMoment) {
  const double f = 23e6;
  for (double d = 0.0; d < unambiguous_range(f); d += 0.25) {
    const Cd b = std::polar(3.0, range_to_phase(d, f));
    const auto r = naive_range(b, f);
    ASSERT_EQ(r.status, PixelStatus::ok);
    EXPECT_NEAR(r.range, d, 1e-9);
    EXPECT_NEAR(r.amplitude, 3.0, 1e-12);
  }
}

TEST(NaiveRange, PhaseAtTheWrapStaysBelowUnambiguousRange) {
  const double f = 23e6;
  const Cf b = std::polar(1.0f, -1e-8f);  // just below 2π
  const auto r = naive_range(b, f);
  EXPECT_EQ(r.status, PixelStatus::ok);
  EXPECT_GE(r.phase, 0.0f);
  EXPECT_LT(r.phase, float(kTwoPi));
  EXPECT_LT(r.range, float(unambiguous_range(f)));
  EXPECT_EQ(wrap_phase(float(kTwoPi)), 0.0f);
  EXPECT_EQ(wrap_phase(-std::numeric_limits<float>::denorm_min()), 0.0f);
}

TEST(NaiveRange, ZeroNanAndHugeInputsAreFlagged) {
  EXPECT_EQ(naive_range(Cf(0, 0), 23e6).status, PixelStatus::no_signal);
  EXPECT_EQ(naive_range(Cf(0.01f, 0), 23e6, 0.1f).status, PixelStatus::no_signal);
  const auto nan = naive_range(Cf(std::numeric_limits<float>::quiet_NaN(), 0), 23e6);
  EXPECT_EQ(nan.status, PixelStatus::invalid_measurement);
  EXPECT_EQ(nan.range, 0.0f);
  const auto huge = naive_range(Cf(3e38f, -3e38f), 23e6);
  EXPECT_TRUE(std::isfinite(huge.range));
  EXPECT_TRUE(std::isfinite(huge.amplitude));
  EXPECT_EQ(naive_range(Cf(1, 0), -1.0).status, PixelStatus::bad_parameter);
}

TEST(TwoFrequency, GcdOfFrequencies) {
  EXPECT_DOUBLE_EQ(frequency_gcd(16e6, 23e6), 1e6);
  EXPECT_DOUBLE_EQ(frequency_gcd(11e6, 22e6), 11e6);
  EXPECT_DOUBLE_EQ(frequency_gcd(20e6, 30e6), 10e6);
  EXPECT_EQ(frequency_gcd(0.0, 30e6), 0.0);
}

TEST(TwoFrequency, UnwrapsOverTheExtendedRange16And23MHz) {
  TwoFrequencyConfig config{
      .low_frequency_hz = 16e6, .high_frequency_hz = 23e6, .noise_sigma = 1e-3};
  const TwoFrequencyUnwrapper unwrapper(config);
  EXPECT_NEAR(unwrapper.extended_range_m(), kSpeedOfLight / 2e6, 1e-6);  // 149.9 m
  for (double d = 0.01; d < unwrapper.extended_range_m(); d += 0.73) {
    const Cd b1 = std::polar(1.0, range_to_phase(d, 16e6));
    const Cd b2 = std::polar(0.8, range_to_phase(d, 23e6));
    const auto r = unwrapper.solve(b1, b2);
    ASSERT_EQ(r.status, PixelStatus::ok) << "d = " << d;
    EXPECT_NEAR(r.range, d, 1e-6) << "d = " << d;
    EXPECT_EQ(r.low_wraps, int(std::floor(d / unambiguous_range(16e6))));
  }
}

TEST(TwoFrequency, NoisyInputNoiseWeightedAndFlaggedWhenAmbiguous) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double sigma = 0.01;  // SNR 100:1 per component
  const TwoFrequencyUnwrapper unwrapper(
      {.low_frequency_hz = 16e6, .high_frequency_hz = 23e6, .noise_sigma = sigma});
  int ok = 0, wrong_and_unflagged = 0;
  for (int i = 0; i < 2000; ++i) {
    const double d = 1.0 + 0.07 * i;
    const Cd b1 = std::polar(1.0, range_to_phase(d, 16e6)) + sigma * Cd(noise(rng), noise(rng));
    const Cd b2 = std::polar(1.0, range_to_phase(d, 23e6)) + sigma * Cd(noise(rng), noise(rng));
    const auto r = unwrapper.solve(b1, b2);
    ASSERT_TRUE(std::isfinite(r.range));
    if (r.status == PixelStatus::ok) {
      ++ok;
      if (std::fabs(r.range - d) > 5 * r.sigma_range) ++wrong_and_unflagged;
    }
  }
  EXPECT_GT(ok, 1900);
  EXPECT_LE(wrong_and_unflagged, 2);
  // Noise far larger than the wrap spacing allows: the χ² gap collapses → ambiguous.
  const TwoFrequencyUnwrapper noisy(
      {.low_frequency_hz = 16e6, .high_frequency_hz = 23e6, .noise_sigma = 0.5});
  int ambiguous = 0;
  for (int i = 0; i < 200; ++i) {
    const double d = 1.0 + 0.7 * i;
    const auto r = noisy.solve(std::polar(1.0, range_to_phase(d, 16e6)),
                               std::polar(1.0, range_to_phase(d, 23e6)));
    ambiguous += r.status == PixelStatus::ambiguous;
  }
  EXPECT_EQ(ambiguous, 200);
}

TEST(TwoFrequency, HarmonicPairFusesWithinBaseRange) {
  const double f = 20e6;
  const TwoFrequencyUnwrapper unwrapper(
      {.low_frequency_hz = f, .high_frequency_hz = 2 * f, .noise_sigma = 1e-3});
  EXPECT_NEAR(unwrapper.extended_range_m(), unambiguous_range(f), 1e-9);
  for (double d = 0.05; d < unambiguous_range(f); d += 0.31) {
    const auto r = unwrapper.solve(std::polar(1.0f, float(range_to_phase(d, f))),
                                   std::polar(1.0f, float(range_to_phase(d, 2 * f))));
    EXPECT_EQ(r.status, PixelStatus::ok);
    EXPECT_NEAR(r.range, d, 1e-4);
  }
}

TEST(TwoFrequency, ConfiguredMaxRangeAndRangeNearZero) {
  const TwoFrequencyUnwrapper limited({.low_frequency_hz = 16e6,
                                       .high_frequency_hz = 23e6,
                                       .max_range_m = 40.0,
                                       .noise_sigma = 1e-3});
  EXPECT_NEAR(limited.search_range_m(), 40.0, 1e-12);
  const double d = 33.3;
  const auto r = limited.solve(std::polar(1.0, range_to_phase(d, 16e6)),
                               std::polar(1.0, range_to_phase(d, 23e6)));
  EXPECT_EQ(r.status, PixelStatus::ok);
  EXPECT_NEAR(r.range, d, 1e-6);
  // Just below zero range (phase at the wrap) maps to just below the extended range.
  const TwoFrequencyUnwrapper full({.low_frequency_hz = 16e6, .high_frequency_hz = 23e6});
  const auto z = full.solve(std::polar(1.0, range_to_phase(-1e-4, 16e6)),
                            std::polar(1.0, range_to_phase(-1e-4, 23e6)));
  EXPECT_EQ(z.status, PixelStatus::ok);
  EXPECT_NEAR(z.range, full.extended_range_m() - 1e-4, 1e-6);
}

TEST(TwoFrequency, BadInputsAndBadConfig) {
  const TwoFrequencyUnwrapper unwrapper({.low_frequency_hz = 16e6, .high_frequency_hz = 23e6});
  EXPECT_EQ(unwrapper.solve(Cf(0, 0), Cf(1, 0)).status, PixelStatus::no_signal);
  EXPECT_EQ(unwrapper.solve(Cf(std::numeric_limits<float>::infinity(), 0), Cf(1, 0)).status,
            PixelStatus::invalid_measurement);
  const auto huge = unwrapper.solve(Cf(3e38f, 3e38f), Cf(-3e38f, 1));
  EXPECT_TRUE(std::isfinite(huge.range) && std::isfinite(huge.chi2_best));
  EXPECT_THROW(TwoFrequencyUnwrapper({.low_frequency_hz = 23e6, .high_frequency_hz = 16e6}),
               std::invalid_argument);
  EXPECT_THROW(TwoFrequencyUnwrapper(
                   {.low_frequency_hz = 16e6, .high_frequency_hz = 23e6, .noise_sigma = 0}),
               std::invalid_argument);
  // gcd 1 Hz → 150 000 km extended range: too many candidates unless max_range_m is set.
  EXPECT_THROW(TwoFrequencyUnwrapper({.low_frequency_hz = 16e6, .high_frequency_hz = 16e6 + 1}),
               std::invalid_argument);
  EXPECT_NO_THROW(TwoFrequencyUnwrapper(
      {.low_frequency_hz = 16e6, .high_frequency_hz = 16e6 + 1, .max_range_m = 100.0}));
}

// ---- two-Dirac fit --------------------------------------------------------------------------

template <class T>
std::vector<Complex<T>> dirac_moments(std::initializer_list<std::pair<double, double>> returns,
                                      int m = 4) {
  std::vector<Complex<T>> b(m + 1);
  for (int j = 0; j <= m; ++j) {
    Complex<double> acc = 0;
    for (auto [w, phi] : returns) acc += std::polar(w, j * phi);
    b[j] = Complex<T>(acc);
  }
  return b;
}

TEST(TwoDirac, RecoversTwoDiracsExactlyInDouble) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> phase(0.0, kTwoPi), weight(0.2, 2.0);
  for (int trial = 0; trial < 2000; ++trial) {
    double p1 = phase(rng), p2 = phase(rng);
    const double sep = std::fabs(std::remainder(p1 - p2, kTwoPi));
    if (sep < 0.3) continue;
    double w1 = weight(rng), w2 = weight(rng);
    const auto b = dirac_moments<double>({{w1, p1}, {w2, p2}});
    const auto fit = two_dirac_fit<double>(b, 11e6, {.relative_weight_threshold = 0.0});
    ASSERT_EQ(fit.status, PixelStatus::ok);
    ASSERT_EQ(fit.returns, 2);
    if (p1 > p2) {
      std::swap(p1, p2);
      std::swap(w1, w2);
    }
    EXPECT_NEAR(fit.phase[0], p1, 1e-9);
    EXPECT_NEAR(fit.phase[1], p2, 1e-9);
    EXPECT_NEAR(fit.weight[0], w1, 1e-9 * w1);
    EXPECT_NEAR(fit.weight[1], w2, 1e-9 * w2);
  }
}

TEST(TwoDirac, RecoversTwoDiracsInFloat) {
  const auto b = dirac_moments<float>({{1.0, 1.0}, {0.4, 2.5}});
  const auto fit = two_dirac_fit<float>(b, 11e6);
  ASSERT_EQ(fit.returns, 2);
  EXPECT_NEAR(fit.phase[0], 1.0f, 1e-4f);
  EXPECT_NEAR(fit.phase[1], 2.5f, 1e-4f);
  EXPECT_NEAR(fit.weight[0], 1.0f, 1e-4f);
  EXPECT_NEAR(fit.weight[1], 0.4f, 1e-4f);
}

TEST(TwoDirac, FirstReturnIsTheRangeAt11MHz) {
  // Seed 000 Fig. 11: the Dirac-δ model uses 11, 22, 33, 44 MHz → base 11 MHz, b_1..b_4.
  const double f = 11e6;
  const auto b = dirac_moments<double>(
      {{0.5, range_to_phase(7.0, f)}, {1.0, range_to_phase(3.0, f)}});  // 3 m direct, 7 m indirect
  const auto fit = two_dirac_fit<double>(b, f);
  EXPECT_EQ(fit.first.status, PixelStatus::ok);
  EXPECT_NEAR(fit.first.range, 3.0, 1e-9);
  EXPECT_NEAR(fit.first.amplitude, 1.0, 1e-9);
}

TEST(TwoDirac, SingleReturnAndWeakFirstReturn) {
  const auto single = two_dirac_fit<double>(dirac_moments<double>({{2.0, 4.0}}), 11e6);
  EXPECT_EQ(single.status, PixelStatus::ok);
  EXPECT_EQ(single.returns, 1);
  EXPECT_NEAR(single.phase[0], 4.0, 1e-9);
  EXPECT_NEAR(single.weight[0], 2.0, 1e-9);
  // A first return under 5 % of the strongest is not the range.
  const auto weak = two_dirac_fit<double>(dirac_moments<double>({{0.01, 1.0}, {1.0, 3.0}}), 11e6);
  EXPECT_EQ(weak.returns, 1);
  EXPECT_NEAR(weak.first.phase, 3.0, 1e-6);
}

TEST(TwoDirac, CloseReturnsMergeGracefully) {
  const auto fit = two_dirac_fit<float>(dirac_moments<float>({{1.0, 2.0}, {1.0, 2.01}}), 11e6);
  EXPECT_EQ(fit.returns, 1);
  EXPECT_TRUE(fit.status == PixelStatus::merged_returns || fit.status == PixelStatus::ok);
  EXPECT_NEAR(fit.first.phase, 2.005f, 0.02f);
  EXPECT_NEAR(fit.first.amplitude, 2.0f, 0.05f);
}

TEST(TwoDirac, NoiseAt70To1StaysBoundedAndNearTruth) {
  // Seed 000 Fig. 11 simulates SNR 70:1.
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 1.0f / 70.0f);
  int close = 0;
  const int trials = 1000;
  for (int t = 0; t < trials; ++t) {
    auto b = dirac_moments<float>({{1.0, 1.0}, {0.5, 3.0}});
    for (auto& z : b) z += Cf(noise(rng), noise(rng));
    const auto fit = two_dirac_fit<float>(b, 11e6);
    ASSERT_TRUE(std::isfinite(fit.first.range) && std::isfinite(fit.first.amplitude));
    ASSERT_GE(fit.returns, 0);
    ASSERT_LE(fit.returns, 2);
    close += std::fabs(fit.first.phase - 1.0f) < 0.1f;
  }
  EXPECT_GT(close, trials * 9 / 10);
}

TEST(TwoDirac, DegenerateAndGarbageInputsNeverNaN) {
  EXPECT_EQ(two_dirac_fit<float>(std::vector<Cf>(5), 11e6).status, PixelStatus::no_signal);
  EXPECT_EQ(two_dirac_fit<float>(std::vector<Cf>(4, Cf(1, 0)), 11e6).status,
            PixelStatus::bad_parameter);
  std::vector<Cf> with_nan(5, Cf(1, 0));
  with_nan[3] = Cf(std::numeric_limits<float>::quiet_NaN(), 0);
  EXPECT_EQ(two_dirac_fit<float>(with_nan, 11e6).status, PixelStatus::invalid_measurement);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> any(-1.0f, 1.0f);
  for (int t = 0; t < 20000; ++t) {
    const float scale = t % 3 == 0 ? 1e37f : (t % 3 == 1 ? 1.0f : 1e-30f);
    std::vector<Cf> b(5);
    for (auto& z : b) z = Cf(any(rng) * scale, any(rng) * scale);
    const auto fit = two_dirac_fit<float>(b, 11e6);
    ASSERT_TRUE(std::isfinite(fit.first.range) && std::isfinite(fit.first.amplitude) &&
                std::isfinite(fit.weight[0]) && std::isfinite(fit.weight[1]) &&
                std::isfinite(fit.phase[0]) && std::isfinite(fit.phase[1]))
        << "trial " << t;
    ASSERT_GE(fit.weight[0], 0.0f);
    ASSERT_GE(fit.weight[1], 0.0f);
  }
}

}  // namespace
}  // namespace tofpipe::core
