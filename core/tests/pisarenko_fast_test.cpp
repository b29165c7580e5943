// Fast float Pisarenko estimate/range (pisarenko_fast.hpp) against the double-precision reference
// pisarenko<double> + pisarenko_range (seed 000, Theorem 2, Eq. 4, Sec. 5.1): exact recovery of
// K ≤ m Diracs in float (1e-4, as the reference's float test), agreement on random noisy pixels,
// statuses, scale invariance and garbage input (never NaN).
#include "tofpipe/core/pisarenko_fast.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "mese_test_support.hpp"

namespace tofpipe::core {
namespace {

using testing::Cd;
using testing::kTau;

double circular_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), kTau);
  return std::min(d, kTau - d);
}

std::vector<Complex<float>> to_float(const std::vector<Cd>& b) {
  return std::vector<Complex<float>>(b.begin(), b.end());
}

/// K phases at least `separation` apart, weights in [0.2, 1].
testing::SparseResponse separated(std::mt19937_64& rng, int returns, double separation,
                                  double uniform) {
  std::uniform_real_distribution<double> u(0, kTau), w(0.2, 1.0);
  testing::SparseResponse s;
  s.uniform_mass = uniform;
  for (int attempt = 0; static_cast<int>(s.phase.size()) < returns; ++attempt) {
    if (attempt % 1000 == 999) {
      s.phase.clear();
      s.weight.clear();
    }
    const double p = u(rng);
    bool ok = true;
    for (double q : s.phase) ok &= circular_distance(p, q) >= separation;
    if (ok) {
      s.phase.push_back(p);
      s.weight.push_back(w(rng));
    }
  }
  return s;
}

// Theorem 2 in float: same scenes and thresholds as Pisarenko.RecoversUpToMDiracsFloat.
TEST(PisarenkoFast, RecoversUpToMDiracsFloat) {
  std::mt19937_64 rng(31);
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int returns = 1; returns <= std::min(m, 5); ++returns) {
      for (int trial = 0; trial < 4; ++trial) {
        const auto s = separated(rng, returns, 0.9, trial % 2 ? 0.2 : 0.0);
        const auto r = pisarenko_fast(to_float(s.moments(m)));
        ASSERT_EQ(r.count, returns) << "m=" << m;
        EXPECT_EQ(r.status, PixelStatus::ok) << to_string(r.status) << " m=" << m;
        EXPECT_EQ(r.order, returns);
        EXPECT_NEAR(r.uniform_lambda, s.uniform_mass, 1e-4 * (1 + s.uniform_mass));
        std::vector<int> idx(returns);
        for (int k = 0; k < returns; ++k) idx[k] = k;
        std::sort(idx.begin(), idx.end(), [&](int x, int y) { return s.phase[x] < s.phase[y]; });
        for (int k = 0; k < returns; ++k) {
          EXPECT_LT(circular_distance(r.phase[k], s.phase[idx[k]]), 1e-4) << "m=" << m;
          EXPECT_NEAR(r.weight[k], s.weight[idx[k]], 1e-4 * s.weight[idx[k]]) << "m=" << m;
          EXPECT_GE(r.phase[k], 0.0f);
          EXPECT_LT(r.phase[k], float(kTau));
        }
      }
    }
  }
}

// Agreement with the double reference on 10⁴ random pixels: m = 1..8, 1..m returns at least
// 0.3 rad apart, uniform part 0..30 %, complex noise σ = 10⁻³ b₀ per moment. Agreement: same
// status, and for ok pixels the direct phase within 2·10⁻³ rad and the direct weight within
// 2·10⁻³ b₀. Pixels where either side reports merged_returns (returns closer than the float
// resolution) count as agreeing only if both do.
TEST(PisarenkoFast, RangeAgreesWithDoubleReferenceOnRandomPixels) {
  std::mt19937_64 rng(71);
  std::uniform_real_distribution<double> fraction(0.0, 0.3);
  std::normal_distribution<double> noise(0.0, 1.0);
  int agreed = 0, status_differs = 0, value_differs = 0;
  int reference_float_differs = 0;  // the same rule for pisarenko_range<float>, for context
  double worst_phase = 0, worst_weight = 0;
  const int pixels = 10000;
  for (int p = 0; p < pixels; ++p) {
    const int m = 1 + p % kMaxOrder;
    const int returns = 1 + (p / kMaxOrder) % m;
    const auto s = separated(rng, returns, 0.3, 0.0);
    auto b = s.moments(m);
    double total = 0;
    for (double w : s.weight) total += w;
    b[0] += fraction(rng) * total;
    const double sigma = 1e-3 * b[0].real();
    for (int j = 1; j <= m; ++j) b[j] += sigma * Cd(noise(rng), noise(rng));
    const auto reference = pisarenko_range<double>(b);
    const auto fast = pisarenko_range_fast(to_float(b));
    const auto reference_float = pisarenko_range<float>(to_float(b));
    reference_float_differs +=
        reference_float.status != reference.status ||
        (reference.status == PixelStatus::ok &&
         (circular_distance(reference_float.phase_rad, reference.phase_rad) > 2e-3 ||
          std::abs(reference_float.direct - reference.direct) / b[0].real() > 2e-3));
    ASSERT_TRUE(std::isfinite(fast.phase_rad) && std::isfinite(fast.direct) &&
                std::isfinite(fast.indirect) && std::isfinite(fast.uniform));
    if (fast.status != reference.status) {
      ++status_differs;
      continue;
    }
    if (fast.status != PixelStatus::ok) {
      ++agreed;
      continue;
    }
    const double dphase = circular_distance(fast.phase_rad, reference.phase_rad);
    const double dweight = std::abs(fast.direct - reference.direct) / b[0].real();
    if (dphase > 2e-3 || dweight > 2e-3) {
      ++value_differs;
      continue;
    }
    worst_phase = std::max(worst_phase, dphase);
    worst_weight = std::max(worst_weight, dweight);
    ++agreed;
  }
  std::printf(
      "pisarenko_range_fast vs pisarenko_range<double>: %d agree (worst |dphi| %.2g rad, "
      "|dw|/b0 %.2g), %d status differ, %d values differ; pisarenko_range<float>: %d differ\n",
      agreed, worst_phase, worst_weight, status_differs, value_differs, reference_float_differs);
  EXPECT_GE(agreed, pixels * 97 / 100);
  EXPECT_LE(status_differs + value_differs, pixels * 3 / 100);
  // Not worse than the reference float path by more than 0.5 % of the pixels.
  EXPECT_LE(status_differs + value_differs, reference_float_differs + pixels / 200);
}

// The fast path follows the reference float estimator closely on the same inputs.
TEST(PisarenkoFast, MatchesReferenceFloatEstimator) {
  std::mt19937_64 rng(72);
  int compared = 0, differ = 0;
  for (int p = 0; p < 4000; ++p) {
    const int m = 1 + p % kMaxOrder;
    const auto s = separated(rng, 1 + (p / kMaxOrder) % m, 0.5, 0.1);
    const auto b = to_float(s.moments(m));
    const auto reference = pisarenko<float>(b);
    const auto fast = pisarenko_fast(b);
    if (reference.status != fast.status || reference.count != fast.count) {
      ++differ;
      continue;
    }
    ++compared;
    for (int k = 0; k < fast.count; ++k) {
      EXPECT_LT(circular_distance(fast.phase[k], reference.phase[k]), 1e-4) << p;
      EXPECT_NEAR(fast.weight[k], reference.weight[k], 1e-4 * b[0].real()) << p;
    }
    EXPECT_NEAR(fast.uniform_lambda, reference.uniform_lambda, 1e-4 * b[0].real());
  }
  EXPECT_LE(differ, 40);  // ≤ 1 %: order/status decisions at the tolerance
  EXPECT_GE(compared, 3960);
}

// free_uniform (the model-selection variant: Eq. 4 over j = 1..m, uniform = b0 − Σw) with the
// reference's three polishing steps: the fast path is as close to pisarenko<double> as the
// reference float path is (phases within 2·10⁻³ rad, weights within 2·10⁻³ b₀, same count).
TEST(PisarenkoFast, FreeUniformAndRefineOptionsAsAccurateAsReferenceFloat) {
  std::mt19937_64 rng(73);
  std::normal_distribution<double> noise(0.0, 1e-3);
  PisarenkoOptions<float> options;  // reference defaults: refine_iterations = 3
  options.free_uniform = true;
  PisarenkoOptions<double> double_options;
  double_options.free_uniform = true;
  const auto far_from = [](const PisarenkoResult<double>& truth, const PisarenkoResult<float>& r,
                           double b0) {
    if (truth.count != r.count || truth.status != r.status) return true;
    for (int k = 0; k < r.count; ++k) {
      if (circular_distance(truth.phase[k], r.phase[k]) > 2e-3 ||
          std::abs(truth.weight[k] - r.weight[k]) > 2e-3 * b0)
        return true;
    }
    return std::abs(truth.uniform_lambda - r.uniform_lambda) > 2e-3 * b0;
  };
  int fast_far = 0, reference_far = 0;
  const int pixels = 2000;
  for (int p = 0; p < pixels; ++p) {
    const int m = 2 + p % (kMaxOrder - 1);
    const auto s = separated(rng, 1 + (p / kMaxOrder) % (m - 1), 0.6, 0.2);
    auto bd = s.moments(m);
    for (int j = 1; j <= m; ++j) bd[j] += Cd(noise(rng), noise(rng));
    const auto b = to_float(bd);
    const auto truth = pisarenko<double>(bd, double_options);
    fast_far += far_from(truth, pisarenko_fast(b, options), bd[0].real());
    reference_far += far_from(truth, pisarenko<float>(b, options), bd[0].real());
  }
  std::printf("free_uniform vs pisarenko<double>: fast %d / reference float %d of %d differ\n",
              fast_far, reference_far, pixels);
  EXPECT_LE(fast_far, reference_far + pixels / 100);
}

TEST(PisarenkoFast, StatusesAsReference) {
  const std::vector<Complex<float>> dark = {{0, 0}, {0, 0}};
  EXPECT_EQ(pisarenko_fast(dark).status, PixelStatus::no_signal);
  EXPECT_EQ(pisarenko_range_fast(dark).status, PixelStatus::no_signal);
  const std::vector<Complex<float>> too_short = {{1, 0}};
  EXPECT_EQ(pisarenko_fast(too_short).status, PixelStatus::bad_parameter);
  const std::vector<Complex<float>> nan = {{1, 0}, {std::nanf(""), 0}};
  EXPECT_EQ(pisarenko_fast(nan).status, PixelStatus::invalid_measurement);
  // Indefinite B (|b1| > b0, Prop. 1): flagged, bounded.
  const std::vector<Complex<float>> invalid = {{1, 0}, {1.5f, 0}};
  const auto bad = pisarenko_range_fast(invalid);
  EXPECT_EQ(bad.status, PixelStatus::invalid_measurement);
  EXPECT_TRUE(std::isfinite(bad.phase_rad));
  EXPECT_EQ(pisarenko<float>(invalid).status, PixelStatus::invalid_measurement);
  // Pure uniform light: no return.
  const std::vector<Complex<float>> uniform = {{1, 0}, {0, 0}, {0, 0}, {0, 0}};
  EXPECT_EQ(pisarenko_range_fast(uniform).status, pisarenko_range<float>(uniform).status);
  testing::SparseResponse r{{1.0}, {1.0}, 0.1};
  EXPECT_EQ(pisarenko_range_fast(to_float(r.moments(3)), {.relative_threshold = 0.0}).status,
            PixelStatus::bad_parameter);
}

TEST(PisarenkoFast, ScaleInvariantWithoutOverflow) {
  const testing::SparseResponse s{{0.7, 3.0}, {0.8, 0.3}, 0.1};
  const auto unit = to_float(s.moments(5));
  const auto reference = pisarenko_fast(unit);
  ASSERT_EQ(reference.count, 2);
  for (float factor : {1e-30f, 1e-12f, 1e12f, 1e30f}) {
    auto b = unit;
    for (auto& x : b) x *= factor;
    const auto r = pisarenko_fast(b);
    ASSERT_EQ(r.count, 2) << factor;
    EXPECT_EQ(r.status, PixelStatus::ok) << factor;
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(r.phase[k], reference.phase[k], 1e-5f) << factor;
      EXPECT_NEAR(r.weight[k] / factor, reference.weight[k], 1e-5f) << factor;
    }
    EXPECT_NEAR(r.uniform_lambda / factor, 0.1f, 1e-5f) << factor;
  }
}

TEST(PisarenkoFast, GarbageNeverProducesNaN) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> expo(-18.0, 18.0), unit(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 5);
  for (int trial = 0; trial < 5000; ++trial) {
    const int m = 1 + trial % kMaxOrder;
    const double level = std::pow(10.0, expo(rng));
    std::vector<Complex<float>> b(m + 1);
    for (int j = 0; j <= m; ++j) {
      const int kind = pick(rng);
      const double mag = kind == 0 ? 0.0 : kind == 1 ? level * 1e3 : level;
      b[j] = Complex<float>(float(mag * unit(rng)), j == 0 ? 0.0f : float(mag * unit(rng)));
    }
    const auto r = pisarenko_fast(b);
    ASSERT_LE(r.count, m);
    ASSERT_TRUE(std::isfinite(r.uniform_lambda) && std::isfinite(r.residual) &&
                std::isfinite(r.max_radius_deviation) && std::isfinite(r.residual_norm2));
    for (int k = 0; k < r.count; ++k) {
      ASSERT_TRUE(std::isfinite(r.phase[k]) && std::isfinite(r.weight[k])) << trial;
      ASSERT_GE(r.phase[k], 0.0f);
      ASSERT_LT(r.phase[k], float(kTau));
      ASSERT_GT(r.weight[k], 0.0f);
    }
    const auto range = pisarenko_range_fast(b);
    ASSERT_TRUE(std::isfinite(range.phase_rad) && std::isfinite(range.direct) &&
                std::isfinite(range.indirect) && std::isfinite(range.uniform));
  }
}

}  // namespace
}  // namespace tofpipe::core
