// bias_batch (16 pixels per SIMD Levinson pass) against the scalar bias<double> reference and the
// per-pixel float hot path bias<float> (seed 000, Sec. 4.3: b0 := ε − λ_min(A₀), A₀ = B with zero
// diagonal, so that λ_min = ε = 4·10⁻³·b0 afterwards).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using cd = Complex<double>;
using cf = Complex<float>;
using Pixel = std::array<cf, kMaxSize>;

/// 1..m returns of weight 0.2..1 plus noise, with b0 set to c·(−λ_min(A₀)), c ∈ [0.3, 1.1): B
/// indefinite (c < 1), nearly singular (c ≈ 1) or just positive definite with λ_min < ε (c up to
/// 1 + ε·c); a tenth of the pixels are comfortably positive definite (c = 1.5, nothing to do).
Pixel random_pixel(std::mt19937& rng, int m) {
  std::uniform_real_distribution<double> phase(0.0, kTwoPi), weight(0.2, 1.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<cd> b(m + 1, cd(0.0));
  const int returns = 1 + static_cast<int>(unit(rng) * m) % m;
  for (int k = 0; k < returns; ++k) {
    const double w = weight(rng), p = phase(rng);
    for (int j = 1; j <= m; ++j) b[j] += std::polar(w, j * p);
  }
  for (int j = 1; j <= m; ++j) b[j] += cd(noise(rng), noise(rng));
  const double lambda_zero_diagonal = min_eigen_zero_diagonal<double>(b);
  const double c = unit(rng) < 0.1 ? 1.5 : 0.3 + 0.8 * unit(rng);
  Pixel pixel{};
  pixel[0] = cf(float(c * -lambda_zero_diagonal), 0.0f);
  for (int j = 1; j <= m; ++j) pixel[j] = cf(b[j]);
  return pixel;
}

std::vector<cd> to_double(const Pixel& p, int m) {
  std::vector<cd> b(m + 1);
  for (int j = 0; j <= m; ++j) b[j] = cd(p[j]);
  return b;
}

double harmonic_scale(const Pixel& p, int m) {  // |b0| + 2Σ|b_j| ≥ ‖B‖₂ (toeplitz.hpp)
  double s = std::abs(double(p[0].real()));
  for (int j = 1; j <= m; ++j) s += 2.0 * std::abs(cd(p[j]));
  return s;
}

TEST(BiasBatch, MatchesScalarBiasOnIndefinitePixels) {
  std::mt19937 rng(2026);
  int changed = 0, compared = 0, bit_identical = 0;
  double worst_vs_double = 0, worst_vs_float = 0;  // in units of scale
  for (int m = 1; m <= kMaxOrder; ++m) {
    // 1300 pixels per order (10 400 in all): 81 full passes of 16 lanes and a partial one.
    std::vector<Pixel> pixels(1300);
    for (auto& p : pixels) p = random_pixel(rng, m);
    std::vector<Pixel> batch = pixels;
    std::vector<BiasResult<float>> results(batch.size());
    ASSERT_TRUE(bias_batch(m, batch, float(kDefaultRelativeBias), BiasMode::raise_b0, results));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const std::string where = "m=" + std::to_string(m) + " i=" + std::to_string(i);
      const double scale = harmonic_scale(pixels[i], m);
      // Reference: the double-precision scalar bias on the same (float) moments.
      std::vector<cd> want = to_double(pixels[i], m);
      const double epsilon = kDefaultRelativeBias * want[0].real();  // before biasing
      const BiasResult<double> ref = bias<double>(want, kDefaultRelativeBias, BiasMode::raise_b0);
      // The float solve resolves λ_min to a few ε_float·scale (FloatHotPath in toeplitz_test):
      // only pixels that close to the threshold may decide differently.
      constexpr double kTolerance = 3e-6;  // × scale
      const bool borderline = std::abs(ref.lambda_min_before - epsilon) < kTolerance * scale;
      if (!borderline) {
        ASSERT_EQ(results[i].changed, ref.changed) << where;
      }
      EXPECT_NEAR(results[i].lambda_min_before, ref.lambda_min_before, kTolerance * scale) << where;
      for (int j = 1; j <= m; ++j) EXPECT_EQ(batch[i][j], pixels[i][j]) << where;  // b0 only
      if (!results[i].changed) {
        EXPECT_EQ(batch[i][0], pixels[i][0]) << where;
        continue;
      }
      ++changed;
      EXPECT_EQ(results[i].lambda_min_after, float(kDefaultRelativeBias) * pixels[i][0].real());
      if (ref.changed) {
        const double diff = std::abs(double(batch[i][0].real()) - want[0].real()) / scale;
        worst_vs_double = std::max(worst_vs_double, diff);
        EXPECT_LT(diff, kTolerance) << where;
      }
      // Afterwards λ_min(B) = ε (checked in double precision on the biased float moments).
      const double after = min_eigen<double>(to_double(batch[i], m)).lambda;
      EXPECT_NEAR(after, epsilon, kTolerance * scale) << where;
      EXPECT_GT(after, 0.0) << where;  // positive definite: what the MESE needs
      // The per-pixel float hot path, whose iteration each lane repeats.
      Pixel scalar = pixels[i];
      const BiasResult<float> hot =
          bias<float>(std::span<cf>(scalar.data(), m + 1), float(kDefaultRelativeBias));
      if (hot.changed) {
        ++compared;
        bit_identical += scalar[0] == batch[i][0];
        const double d = std::abs(double(scalar[0].real()) - batch[i][0].real()) / scale;
        worst_vs_float = std::max(worst_vs_float, d);
        EXPECT_LT(d, 64 * std::numeric_limits<float>::epsilon()) << where;
      }
    }
  }
  EXPECT_GT(changed, 8000);  // the pixels really were indefinite or nearly singular
  std::printf(
      "bias_batch: %d biased, vs bias<double> worst %.3g·scale, vs bias<float> %d of %d "
      "bit-identical, worst %.3g·scale\n",
      changed, worst_vs_double, bit_identical, compared, worst_vs_float);
}

TEST(BiasBatch, ScaleHarmonicsModeAndBadInput) {
  std::mt19937 rng(7);
  const int m = 4;
  std::vector<Pixel> pixels(40);
  for (auto& p : pixels) p = random_pixel(rng, m);
  pixels[3][2] = cf(std::numeric_limits<float>::quiet_NaN(), 0.0f);  // left alone, as bias()
  pixels[5].fill(cf(0.0f));                                          // B = 0: b0 := 0
  std::vector<Pixel> batch = pixels;
  std::vector<BiasResult<float>> results(batch.size());
  ASSERT_TRUE(bias_batch(m, batch, 4e-3f, BiasMode::scale_harmonics, results));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    if (i == 3) continue;  // NaN: checked below
    Pixel scalar = pixels[i];
    const BiasResult<float> want =
        bias<float>(std::span<cf>(scalar.data(), m + 1), 4e-3f, BiasMode::scale_harmonics);
    ASSERT_EQ(results[i].changed, want.changed) << i;
    const double scale = harmonic_scale(pixels[i], m);
    EXPECT_NEAR(results[i].scale, want.scale, 1e-4) << i;
    for (int j = 0; j <= m; ++j) {
      EXPECT_NEAR(std::abs(cd(batch[i][j]) - cd(scalar[j])), 0.0, 3e-6 * scale + 1e-30) << i;
    }
  }
  EXPECT_TRUE(std::isnan(batch[3][2].real()));
  EXPECT_FALSE(results[3].changed);
  // Size mismatch and order out of range: refused, nothing touched.
  std::vector<BiasResult<float>> short_results(3);
  EXPECT_FALSE(bias_batch(m, batch, 4e-3f, BiasMode::raise_b0, short_results));
  EXPECT_FALSE(bias_batch(kMaxOrder + 1, batch, 4e-3f, BiasMode::raise_b0, results));
}

}  // namespace
}  // namespace tofpipe::core
