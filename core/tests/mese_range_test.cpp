// MESE range (seed 000, Sec. 5.3): critical-point polynomial, EXACT vs FAST agreement.
#include "tofpipe/core/mese_range.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <span>
#include <vector>

#include "mese_test_support.hpp"
#include "tofpipe/core/polynomial.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using testing::Cd;
using testing::kTau;

double circular_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), kTau);
  return std::min(d, kTau - d);
}

// Sec. 5.3's polynomial equals z^m D'(φ) / i on the unit circle (checked against a central
// difference of D), which fixes the orientation of (j − k).
TEST(MeseRangeTest, CriticalPolynomialIsDerivativeOfD) {
  std::mt19937_64 rng(31);
  for (int m = 1; m <= 8; ++m) {
    const auto b = testing::random_sparse(rng, 1 + m / 2, 0.05).moments(m);
    const auto model = mese_prepare<double>(b);
    std::array<Cd, 2 * kMaxOrder + 1> c{};
    const int degree = mese_critical_polynomial(model, c);
    ASSERT_EQ(degree, 2 * m);
    for (double phi : {0.1, 1.3, 2.9, 4.2, 5.8}) {
      const Cd z = std::polar(1.0, phi);
      const Cd value = polynomial_eval<double>(std::span<const Cd>(c.data(), degree + 1), z);
      const Cd derivative = value * Cd(0, 1) / std::pow(z, m);
      const double h = 1e-5;
      const double numeric =
          (mese_denominator(model, phi + h) - mese_denominator(model, phi - h)) / (2 * h);
      EXPECT_NEAR(derivative.real(), numeric, 1e-6 * model.cos_coeff[0]) << "m=" << m;
      EXPECT_NEAR(derivative.imag(), 0.0, 1e-9 * model.cos_coeff[0]) << "m=" << m;
      double d, d1, d2;
      mese_denominator_derivatives(model, phi, d, d1, d2);
      EXPECT_NEAR(d1, numeric, 1e-6 * model.cos_coeff[0]);
      const double numeric2 = (mese_denominator(model, phi + h) - 2 * mese_denominator(model, phi) +
                               mese_denominator(model, phi - h)) /
                              (h * h);
      EXPECT_NEAR(d2, numeric2, 1e-3 * model.cos_coeff[0] * m * m);
    }
  }
}

// One return plus a uniform part: D is symmetric about the return, so the MESE peak sits exactly
// on it for every m; range = c φ / (4π f) (conventions.hpp).
TEST(MeseRangeTest, SingleReturnPeakIsAtTheReturn) {
  const double f = 20e6;
  for (int m = 1; m <= 8; ++m) {
    for (double phi0 : {0.0, 0.4, 3.0, 6.2}) {
      testing::SparseResponse r{{phi0}, {1.0}, 0.05};
      const auto b = r.moments(m);
      const MeseRangeOptions options{.relative_threshold = 0.1, .base_frequency_hz = f};
      const auto exact = mese_range_exact(mese_prepare<double>(b), options);
      std::vector<Complex<float>> bf(b.begin(), b.end());
      const auto fast = mese_range_fast(mese_prepare<float>(bf), options);
      ASSERT_EQ(exact.status, PixelStatus::ok);
      ASSERT_EQ(fast.status, PixelStatus::ok);
      EXPECT_LT(circular_distance(exact.phase_rad, phi0), 1e-9) << "m=" << m;
      EXPECT_LT(circular_distance(fast.phase_rad, phi0), 1e-4) << "m=" << m;
      EXPECT_NEAR(exact.range_m, phase_to_range(exact.phase_rad, f), 1e-12);
      // Side lobes of the Dirichlet kernel in D add small local maxima; they stay below 10 %.
      EXPECT_GE(exact.peak_count, 1);
      EXPECT_DOUBLE_EQ(exact.peak_density, exact.max_density);
      EXPECT_GE(exact.phase_rad, 0.0);
      EXPECT_LT(exact.phase_rad, kTau);
    }
  }
}

TEST(MeseRangeTest, FirstPeakAboveThresholdIsChosen) {
  // Weaker early return at 1.0, stronger later return at 3.0 (m = 6, well separated).
  testing::SparseResponse r{{1.0, 3.0}, {0.8, 1.0}, 0.05};
  const auto b = r.moments(6);
  const auto model = mese_prepare<double>(b);
  const auto all = mese_range_exact(model, {.relative_threshold = 1e-6});
  ASSERT_EQ(all.status, PixelStatus::ok);
  int weak = -1, strong = -1;
  for (int i = 0; i < all.peak_count; ++i) {
    if (circular_distance(all.peak_phase[i], 1.0) < 0.02) weak = i;
    if (circular_distance(all.peak_phase[i], 3.0) < 0.02) strong = i;
  }
  ASSERT_GE(weak, 0);
  ASSERT_GE(strong, 0);
  const double ratio = all.peak_density_of[weak] / all.peak_density_of[strong];
  ASSERT_LT(ratio, 0.95);
  EXPECT_DOUBLE_EQ(all.max_density, all.peak_density_of[strong]);
  const auto low = mese_range_exact(model, {.relative_threshold = 0.5 * ratio});
  EXPECT_DOUBLE_EQ(low.phase_rad, all.peak_phase[weak]);
  const double high_threshold = 0.5 * (1.0 + ratio);
  const auto high = mese_range_exact(model, {.relative_threshold = high_threshold});
  EXPECT_DOUBLE_EQ(high.phase_rad, all.peak_phase[strong]);
  EXPECT_DOUBLE_EQ(high.peak_density, high.max_density);
  std::vector<Complex<float>> bf(b.begin(), b.end());
  const auto fast =
      mese_range_fast(mese_prepare<float>(bf), {.relative_threshold = high_threshold});
  EXPECT_LT(circular_distance(fast.phase_rad, high.phase_rad), 1e-4);
  const auto fast_low =
      mese_range_fast(mese_prepare<float>(bf), {.relative_threshold = 0.5 * ratio});
  EXPECT_LT(circular_distance(fast_low.phase_rad, low.phase_rad), 1e-4);
}

// Noise makes B indefinite (Prop. 1): plain prepare flags it, biased prepare repairs it (Sec. 4.3)
// and the range is then reported with status `biased`, still near the true return.
TEST(MeseRangeTest, BiasedMeasurementGivesBiasedStatus) {
  testing::SparseResponse r{{2.5}, {1.0}, 0.0};
  auto b = r.moments(4);
  b[1] *= 1.02;  // |b1| > b0: no density has these moments
  EXPECT_EQ(mese_prepare<double>(b).status, PixelStatus::invalid_measurement);
  const auto model = mese_prepare_biased<double>(b);
  ASSERT_EQ(model.status, PixelStatus::biased);
  const auto exact = mese_range_exact(model);
  EXPECT_EQ(exact.status, PixelStatus::biased);
  EXPECT_LT(circular_distance(exact.phase_rad, 2.5), 0.05);
  std::vector<Complex<float>> bf(b.begin(), b.end());
  const auto fast = mese_range_fast(mese_prepare_biased<float>(bf));
  EXPECT_EQ(fast.status, PixelStatus::biased);
  EXPECT_LT(circular_distance(fast.phase_rad, exact.phase_rad), 1e-3);
  // Valid data passes through unchanged with status ok.
  testing::SparseResponse clean{{1.0}, {1.0}, 0.5};
  EXPECT_EQ(mese_prepare_biased<double>(clean.moments(3)).status, PixelStatus::ok);
}

TEST(MeseRangeTest, StatusesAreReported) {
  const std::vector<Cd> invalid = {Cd(1, 0), Cd(1.2, 0)};
  EXPECT_EQ(mese_range_exact(mese_prepare<double>(invalid)).status,
            PixelStatus::invalid_measurement);
  const std::vector<Complex<float>> invalid_f = {{1, 0}, {1.2f, 0}};
  EXPECT_EQ(mese_range_fast(mese_prepare<float>(invalid_f)).status,
            PixelStatus::invalid_measurement);
  const std::vector<Cd> uniform = {Cd(1, 0), Cd(0, 0), Cd(0, 0)};
  EXPECT_EQ(mese_range_exact(mese_prepare<double>(uniform)).status, PixelStatus::no_return);
  EXPECT_EQ(mese_range_fast(mese_prepare<double>(uniform)).status, PixelStatus::no_return);
  const std::vector<Cd> dark = {Cd(0, 0), Cd(0, 0)};
  EXPECT_EQ(mese_range_exact(mese_prepare<double>(dark)).status, PixelStatus::no_signal);
  testing::SparseResponse r{{1.0}, {1.0}, 0.1};
  const auto model = mese_prepare<double>(r.moments(3));
  EXPECT_EQ(mese_range_exact(model, {.relative_threshold = 0.0}).status,
            PixelStatus::bad_parameter);
  EXPECT_EQ(mese_range_fast(model, {.relative_threshold = 1.5}).status, PixelStatus::bad_parameter);
}

// FAST (float, grid + Newton) vs EXACT (double, roots of the degree-2m polynomial) on 10⁵ random
// pixels: 1..m returns, uniform part, measurement noise, biased to λ_min ≥ 4e-3 b0 (Sec. 6).
TEST(MeseRangeTest, FastAgreesWithExactOnRandomPixels) {
  std::mt19937_64 rng(20251212);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int pixels = 100000;
  int disagree = 0, status_mismatch = 0, near_tie = 0, compared = 0;
  for (int p = 0; p < pixels; ++p) {
    const int m = 2 + p % 7;
    const int returns = 1 + static_cast<int>(rng() % m);
    auto r = testing::random_sparse(rng, returns, 0.3 * unit(rng) * unit(rng));
    auto b = r.moments(m);
    const double sigma = 1e-3 * b[0].real();
    for (int j = 1; j <= m; ++j) b[j] += Cd(sigma * noise(rng), sigma * noise(rng));
    std::vector<Cd> biased = b;
    bias<double>(biased, 4e-3);
    std::vector<Complex<float>> bf(biased.begin(), biased.end());
    const auto exact = mese_range_exact(mese_prepare<double>(biased));
    const auto fast = mese_range_fast(mese_prepare<float>(bf));
    if (exact.status != fast.status) {
      ++status_mismatch;
      continue;
    }
    if (exact.status != PixelStatus::ok) continue;
    ++compared;
    if (circular_distance(exact.phase_rad, fast.phase_rad) > 1e-4) {
      ++disagree;
      // A disagreement is excusable when some peak sits at the threshold (the float density of a
      // peak is ~1e-4 off) or two peaks nearly merge (the 8m grid sees one).
      bool tie = false;
      for (int i = 0; i < exact.peak_count; ++i)
        if (std::abs(exact.peak_density_of[i] / exact.max_density - 0.1) < 1e-2) tie = true;
      if (exact.peak_count != fast.peak_count) tie = true;
      if (tie) ++near_tie;
    }
  }
  std::printf(
      "FAST vs EXACT: %d pixels, %d compared, %d status mismatches, %d phase disagreements "
      "(> 1e-4 rad) of which %d at a threshold tie or peak-count difference; rate %.2e\n",
      pixels, compared, status_mismatch, disagree, near_tie,
      static_cast<double>(disagree + status_mismatch) / pixels);
  EXPECT_GT(compared, pixels * 9 / 10);
  EXPECT_LE(disagree + status_mismatch, pixels / 1000);
}

// mese_range_fast_batch on the same 10⁵ pixels as above, grouped by order so that the minima of
// consecutive pixels share the SIMD lanes (plus a mixed-order tail with fallback models): it must
// agree with EXACT as well as the per-pixel FAST call does, and with the per-pixel call itself.
TEST(MeseRangeTest, FastBatchAgreesWithExactOnRandomPixels) {
  std::mt19937_64 rng(20251212);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int pixels = 100000;
  std::array<std::vector<MeseModel<float>>, kMaxSize> fast_models;
  std::array<std::vector<MeseRange<double>>, kMaxSize> exact_results;
  for (int p = 0; p < pixels; ++p) {
    const int m = 2 + p % 7;
    const int returns = 1 + static_cast<int>(rng() % m);
    auto r = testing::random_sparse(rng, returns, 0.3 * unit(rng) * unit(rng));
    auto b = r.moments(m);
    const double sigma = 1e-3 * b[0].real();
    for (int j = 1; j <= m; ++j) b[j] += Cd(sigma * noise(rng), sigma * noise(rng));
    std::vector<Cd> biased = b;
    bias<double>(biased, 4e-3);
    std::vector<Complex<float>> bf(biased.begin(), biased.end());
    fast_models[m].push_back(mese_prepare<float>(bf));
    exact_results[m].push_back(mese_range_exact(mese_prepare<double>(biased)));
  }
  int disagree = 0, status_mismatch = 0, differs_from_single = 0, compared = 0;
  for (int m = 2; m <= 8; ++m) {
    std::vector<MeseRange<float>> batch(fast_models[m].size());
    ASSERT_TRUE(mese_range_fast_batch(fast_models[m], {}, batch));
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const auto& exact = exact_results[m][i];
      const auto single = mese_range_fast(fast_models[m][i]);
      ASSERT_TRUE(std::isfinite(batch[i].phase_rad) && std::isfinite(batch[i].peak_density));
      if (single.status != batch[i].status ||
          circular_distance(single.phase_rad, batch[i].phase_rad) > 1e-5)
        ++differs_from_single;
      if (exact.status != batch[i].status) {
        ++status_mismatch;
        continue;
      }
      if (exact.status != PixelStatus::ok) continue;
      ++compared;
      if (circular_distance(exact.phase_rad, batch[i].phase_rad) > 1e-4) ++disagree;
    }
  }
  std::printf(
      "FAST batch vs EXACT: %d pixels, %d compared, %d status mismatches, %d phase "
      "disagreements; %d differ from the per-pixel FAST call\n",
      pixels, compared, status_mismatch, disagree, differs_from_single);
  EXPECT_GT(compared, pixels * 9 / 10);
  EXPECT_LE(disagree + status_mismatch, pixels / 1000);
  EXPECT_LE(differs_from_single, pixels / 10000);
  // Mixed orders and non-ok models in one span: each pixel as the per-pixel call.
  std::vector<MeseModel<float>> mixed;
  for (int m = 2; m <= 8; ++m)
    for (int i = 0; i < 5; ++i) mixed.push_back(fast_models[m][i]);
  const std::vector<Complex<float>> invalid = {{1, 0}, {1.2f, 0}};
  mixed.insert(mixed.begin() + 7, mese_prepare<float>(invalid));
  std::vector<MeseRange<float>> out(mixed.size());
  ASSERT_TRUE(mese_range_fast_batch(mixed, {}, out));
  for (std::size_t i = 0; i < mixed.size(); ++i) {
    const auto single = mese_range_fast(mixed[i]);
    EXPECT_EQ(out[i].status, single.status);
    EXPECT_LT(circular_distance(out[i].phase_rad, single.phase_rad), 1e-5);
  }
  EXPECT_EQ(out[7].status, PixelStatus::invalid_measurement);
  std::vector<MeseRange<float>> wrong_size(mixed.size() - 1);
  EXPECT_FALSE(mese_range_fast_batch(mixed, {}, wrong_size));
}

// Garbage scales (moments ×1e±30, ×1e±15) through the float prepare + FAST paths, per pixel and
// batched: whatever the status, every output is finite and the phase lies in [0, 2π).
TEST(MeseRangeTest, FastPathsStayFiniteOnExtremeScales) {
  std::mt19937_64 rng(5);
  std::vector<MeseModel<float>> models;
  for (double scale : {1e-30, 1e-15, 1.0, 1e15, 1e30}) {
    for (int p = 0; p < 40; ++p) {
      const int m = 1 + p % 8;
      auto b = testing::random_sparse(rng, 1 + p % m, 0.01 * (p % 3)).moments(m);
      std::vector<Complex<float>> bf(m + 1);
      for (int j = 0; j <= m; ++j) bf[j] = Complex<float>(b[j] * scale);
      models.push_back(mese_prepare<float>(bf));
    }
  }
  std::stable_sort(models.begin(), models.end(),
                   [](const auto& a, const auto& b) { return a.m < b.m; });
  std::vector<MeseRange<float>> batch(models.size());
  ASSERT_TRUE(mese_range_fast_batch(models, {}, batch));
  for (std::size_t i = 0; i < models.size(); ++i) {
    for (const auto& r : {batch[i], mese_range_fast(models[i])}) {
      EXPECT_TRUE(std::isfinite(r.phase_rad) && r.phase_rad >= 0 && r.phase_rad < kTau) << i;
      EXPECT_TRUE(std::isfinite(r.peak_density)) << i;
      EXPECT_TRUE(std::isfinite(r.max_density)) << i;
      for (int k = 0; k < r.peak_count; ++k)
        EXPECT_TRUE(std::isfinite(r.peak_phase[k]) && std::isfinite(r.peak_density_of[k])) << i;
    }
  }
}

// The float fast paths evaluate the MESE of b / b₀ (mese.hpp), so scaling the moments by s changes
// no phase and multiplies every density by s. With s a power of two (2^±50, 2^±100 ≈ 1e±30) b × s
// is exact in float and b/b₀ is bit-identical, so the results must be exactly the unit-scale ones
// (in original units q and the old D coefficients spanned 2^∓200 there, outside float: this
// failed before the normalisation). Per-pixel (mese_prepare + mese_range_fast) and batch
// (mese_prepare_batch + mese_range_fast_batch) alike.
TEST(MeseRangeTest, FastPathsAreScaleInvariant) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise(0.0, 1e-3);
  constexpr int kPixels = 64;
  for (int m : {2, 3, 4, 8}) {
    std::vector<std::vector<Cd>> pixels;
    for (int p = 0; p < kPixels; ++p) {
      auto b = testing::random_sparse(rng, 1 + p % m, 0.05 * (p % 3)).moments(m);
      for (int j = 1; j <= m; ++j) b[j] += Cd(noise(rng), noise(rng));
      bias<double>(b, 4e-3);
      pixels.push_back(b);
    }
    auto run = [&](double scale, std::vector<MeseRange<float>>& single,
                   std::vector<MeseRange<float>>& batch) {
      std::array<std::vector<float>, kMaxSize> re, im;
      std::array<std::span<const float>, kMaxSize> rs{}, is{};
      single.clear();
      for (int j = 0; j <= m; ++j) {
        re[j].resize(kPixels);
        im[j].resize(kPixels);
      }
      for (int p = 0; p < kPixels; ++p) {
        std::vector<Complex<float>> bf(m + 1);
        for (int j = 0; j <= m; ++j) {
          bf[j] = Complex<float>(pixels[p][j] * scale);
          re[j][p] = bf[j].real();
          im[j][p] = bf[j].imag();
        }
        single.push_back(mese_range_fast(mese_prepare<float>(bf)));
      }
      for (int j = 0; j <= m; ++j) {
        rs[j] = re[j];
        is[j] = im[j];
      }
      std::vector<MeseModel<float>> models(kPixels);
      ASSERT_TRUE(mese_prepare_batch(m, rs, is, models));
      batch.resize(kPixels);
      ASSERT_TRUE(mese_range_fast_batch(models, {}, batch));
    };
    std::vector<MeseRange<float>> unit_single, unit_batch;
    run(1.0, unit_single, unit_batch);
    for (double scale : {0x1p-100, 0x1p-50, 0x1p50, 0x1p100}) {
      std::vector<MeseRange<float>> single, batch;
      run(scale, single, batch);
      for (int p = 0; p < kPixels; ++p) {
        for (int path = 0; path < 2; ++path) {
          const MeseRange<float>& want = path == 0 ? unit_single[p] : unit_batch[p];
          const MeseRange<float>& got = path == 0 ? single[p] : batch[p];
          const auto where = ::testing::Message()
                             << "m=" << m << " scale=" << scale << " p=" << p << " path=" << path;
          ASSERT_EQ(got.status, want.status) << where;
          ASSERT_EQ(got.status, PixelStatus::ok) << where;
          ASSERT_EQ(got.peak_count, want.peak_count) << where;
          EXPECT_EQ(got.phase_rad, want.phase_rad) << where;
          EXPECT_EQ(got.max_density, static_cast<float>(want.max_density * scale)) << where;
          for (int k = 0; k < got.peak_count; ++k) {
            EXPECT_EQ(got.peak_phase[k], want.peak_phase[k]) << where;
            EXPECT_EQ(got.peak_density_of[k], static_cast<float>(want.peak_density_of[k] * scale))
                << where;
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace tofpipe::core
