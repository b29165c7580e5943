// fast_bias (16 pixels per vector Levinson pass, relative stop, verified lower end) against the
// per-pixel core::bias (seed 000 Sec. 4.3: λ_min(B) = b_0 + λ_min(A₀), A₀ = B with zero
// diagonal; Sec. 6: ε = 4·10⁻³·b_0) and the double-precision eigenvalue of its output.
#include "tofpipe/calibration/fast_bias.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace tofpipe::calibration {
namespace {

using core::BiasMode;
using core::BiasResult;
using cd = core::Complex<double>;
using cf = core::Complex<float>;
using Pixel = std::array<cf, core::kMaxSize>;
constexpr float kRel = float(core::kDefaultRelativeBias);

/// 1..m returns of weight 0.2..1 plus noise, b_0 = c·(−λ_min(A₀)): c ∈ [0.3, 1.1) (indefinite,
/// nearly singular, or PD with λ_min < ε), a tenth comfortably PD (c = 1.5). As in
/// core/tests/bias_batch_test.cpp; `noise` sets how far from a sparse (singular) B they are.
Pixel random_pixel(std::mt19937& rng, int m, double noise_sigma) {
  std::uniform_real_distribution<double> phase(0.0, 2 * M_PI), weight(0.2, 1.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  std::vector<cd> b(m + 1, cd(0.0));
  const int returns = 1 + int(unit(rng) * m) % m;
  for (int k = 0; k < returns; ++k) {
    const double w = weight(rng), p = phase(rng);
    for (int j = 1; j <= m; ++j) b[j] += std::polar(w, j * p);
  }
  for (int j = 1; j <= m; ++j) b[j] += cd(noise(rng), noise(rng));
  const double lambda = core::min_eigen_zero_diagonal<double>(b);
  const double c = unit(rng) < 0.1 ? 1.5 : 0.3 + 0.8 * unit(rng);
  Pixel pixel{};
  pixel[0] = cf(float(1000.0 * c * -lambda), 0.0f);  // [DN]-like magnitudes
  for (int j = 1; j <= m; ++j) pixel[j] = cf(1000.0 * b[j]);
  return pixel;
}

std::vector<cd> to_double(const Pixel& p, int m) {
  std::vector<cd> b(m + 1);
  for (int j = 0; j <= m; ++j) b[j] = cd(p[j]);
  return b;
}

double harmonic_scale(const Pixel& p, int m) {
  double s = 0;
  for (int j = 1; j <= m; ++j) s += 2.0 * std::abs(cd(p[j]));
  return s;
}

void check_against_core(BiasMode mode, double noise_sigma, std::uint32_t seed) {
  std::mt19937 rng(seed);
  int changed = 0;
  double worst_lambda = 0, worst_b0 = 0, worst_scale = 0, mean_passes = 0;
  int blocks = 0;
  for (int m = 1; m <= core::kMaxOrder; ++m) {
    std::vector<Pixel> pixels(1000);
    for (auto& p : pixels) p = random_pixel(rng, m, noise_sigma);
    std::vector<Pixel> fast = pixels, slow = pixels;
    std::vector<BiasResult<float>> results(pixels.size());
    const FastBiasParams params{.relative_epsilon = kRel, .mode = mode};
    ASSERT_TRUE(fast_bias(m, fast, params, results));
    for (std::size_t first = 0; first < pixels.size(); first += kFastBiasLanes, ++blocks) {
      FastBiasBlock block;
      const int lanes = int(std::min<std::size_t>(kFastBiasLanes, pixels.size() - first));
      for (int l = 0; l < lanes; ++l)
        for (int j = 0; j <= m; ++j) {
          block.re[j][l] = pixels[first + l][j].real();
          block.im[j][l] = pixels[first + l][j].imag();
        }
      mean_passes += fast_bias_block(m, block, lanes, params).passes;
    }
    const float t = (1.0f + kFastBiasMargin) * kRel;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const std::string where = "m=" + std::to_string(m) + " i=" + std::to_string(i);
      const double scale = harmonic_scale(pixels[i], m);
      const BiasResult<float> ref = core::bias<float>(std::span(slow[i].data(), m + 1), kRel, mode);
      const double b0 = pixels[i][0].real();
      // Decisions agree except within the float solve's resolution of the threshold.
      const std::vector<cd> in = to_double(pixels[i], m);
      const double lambda_exact = core::min_eigen_zero_diagonal<double>(in);
      const bool borderline = std::abs(b0 + lambda_exact - kRel * b0) < 3e-6 * scale;
      if (!borderline) {
        ASSERT_EQ(results[i].changed, ref.changed) << where;
      }
      if (!results[i].changed) {
        for (int j = 0; j <= m; ++j) ASSERT_EQ(fast[i][j], pixels[i][j]) << where;
        continue;
      }
      ++changed;
      // λ_min(A₀): the lower end used is within 1e-4 of the exact value, and below it.
      const double lambda_fast = results[i].lambda_min_before - b0;
      const double error = std::abs(lambda_fast - lambda_exact) / std::abs(lambda_exact);
      worst_lambda = std::max(worst_lambda, error);
      ASSERT_LT(error, 1e-4) << where << " fast " << lambda_fast << " exact " << lambda_exact;
      ASSERT_LE(lambda_fast, lambda_exact + 1e-7 * scale) << where;
      // Guarantee: the float output has λ_min(B') ≥ relative_epsilon·b_0' (b_0' its own b_0).
      const std::vector<cd> out = to_double(fast[i], m);
      const auto eig = core::min_eigen<double>(out);
      ASSERT_GE(eig.lambda, double(kRel) * out[0].real()) << where;
      if (ref.changed && mode == BiasMode::raise_b0) {
        // b_0' = −λ/(1 − t): core::bias's −λ + ε_in up to ε's reference (output vs input b_0).
        const double want = -(ref.lambda_min_before - b0) / (1.0 - t);
        const double e = std::abs(out[0].real() - want) / want;
        worst_b0 = std::max(worst_b0, e);
        ASSERT_LT(e, 1e-4) << where;
        for (int j = 1; j <= m; ++j) ASSERT_EQ(fast[i][j], pixels[i][j]) << where;
      }
      if (ref.changed && mode == BiasMode::scale_harmonics && ref.scale < 1.0f) {
        const double e = std::abs(double(results[i].scale) - ref.scale) / ref.scale;
        worst_scale = std::max(worst_scale, e);
        ASSERT_LT(e, 1e-4) << where;
        ASSERT_EQ(fast[i][0], pixels[i][0]) << where;
      }
    }
  }
  EXPECT_GT(changed, 5000);
  mean_passes /= blocks;
  // Efficiency as a count (not a time): the relative stop and the [proven, hi] bracket keep the
  // vector solve at ~11 Levinson passes per block of 16 here (14 for the nearly singular set with
  // m up to 8; 8–10 on the sim's frames, calibration_bench BM_SimBias); core::min_eigen needs ~20
  // per pixel.
  EXPECT_LT(mean_passes, 16.0);
  std::printf("noise %.3g mode %d: %d changed, worst λ %.2e, b0 %.2e, s %.2e; %.1f passes/block\n",
              noise_sigma, int(mode), changed, worst_lambda, worst_b0, worst_scale, mean_passes);
}

TEST(FastBias, RaiseB0MatchesCoreBiasNoisy) {
  check_against_core(BiasMode::raise_b0, 0.02, 2026);
}
TEST(FastBias, RaiseB0MatchesCoreBiasSparse) {
  check_against_core(BiasMode::raise_b0, 1e-6, 7);  // B nearly singular with repeated λ_min
}
TEST(FastBias, ScaleHarmonicsMatchesCoreBias) {
  check_against_core(BiasMode::scale_harmonics, 0.02, 11);
}

TEST(FastBias, ResultDoesNotDependOnBlockNeighbours) {
  std::mt19937 rng(5);
  constexpr int m = 4;
  std::vector<Pixel> pixels(203);
  for (auto& p : pixels) p = random_pixel(rng, m, 0.01);
  std::vector<Pixel> a = pixels, b(pixels.rbegin(), pixels.rend());
  std::vector<BiasResult<float>> ra(a.size()), rb(b.size());
  ASSERT_TRUE(fast_bias(m, a, {}, ra));
  ASSERT_TRUE(fast_bias(m, b, {}, rb));  // reversed: every pixel in other lanes and blocks
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::size_t k = a.size() - 1 - i;
    ASSERT_EQ(ra[i].changed, rb[k].changed) << i;
    for (int j = 0; j <= m; ++j) {
      ASSERT_EQ(a[i][j].real(), b[k][j].real()) << i;  // bit for bit
      ASSERT_EQ(a[i][j].imag(), b[k][j].imag()) << i;
    }
  }
}

TEST(FastBias, NonFiniteLeftAloneAndNonPositiveB0TakesCoreBias) {
  constexpr int m = 3;
  std::vector<Pixel> pixels(3);
  for (auto& p : pixels) {
    p[0] = cf(-5.0f, 0.0f);  // b_0 ≤ 0: ε from the harmonics (core::bias's rule)
    for (int j = 1; j <= m; ++j) p[j] = cf(100.0f * j, -30.0f);
  }
  pixels[1][2] = cf(NAN, 0.0f);
  pixels[2][0] = cf(0.0f, 0.0f);
  std::vector<Pixel> want = pixels;
  std::vector<BiasResult<float>> results(pixels.size());
  ASSERT_TRUE(fast_bias(m, pixels, {}, results));
  EXPECT_FALSE(results[1].changed);
  EXPECT_TRUE(std::isnan(pixels[1][2].real()));
  EXPECT_EQ(pixels[1][0], want[1][0]);
  for (std::size_t i : {std::size_t(0), std::size_t(2)}) {
    const auto ref = core::bias<float>(std::span(want[i].data(), m + 1), kRel);
    EXPECT_EQ(results[i].changed, ref.changed);
    for (int j = 0; j <= m; ++j) EXPECT_EQ(pixels[i][j], want[i][j]) << i;
  }
  EXPECT_FALSE(fast_bias(core::kMaxOrder + 1, pixels, {}, results));
}

}  // namespace
}  // namespace tofpipe::calibration
