// adaptive_screen (adaptive_screen.hpp) against the full select_model: every pixel the screen
// sends to the MESE must be one select_model calls diffuse, or sparse with more than K_max returns
// (adaptive's policy, BatchSolver). Synthetic pixels: 1–3 Diracs + uniform + noise, smooth
// (wrapped Gaussian) responses, interreflection tails, raw and biased (calibration node, ε = 4e-3),
// m = 2..6 and every K_max < m. Also the bound the screen rests on: 1/tr(B_n⁻¹) ≤ λ_min(B_n).
#include "tofpipe/core/adaptive_screen.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "tofpipe/core/batch.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/model_selection.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using Cf = Complex<float>;

// Moments b_0..b_m of one of several scene kinds (b₀ ≈ 1), plus complex noise σ per component.
std::vector<Cf> make_pixel(int m, int kind, std::mt19937& rng, double sigma, bool biased) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<std::complex<double>> b(m + 1);
  const auto add_dirac = [&](double w, double phi) {
    for (int j = 0; j <= m; ++j) b[j] += std::polar(w, j * phi);
  };
  switch (kind % 5) {
    case 0:  // one return (+ a little uniform)
      add_dirac(1.0, 2 * std::numbers::pi * u(rng));
      b[0] += 0.05 * u(rng);
      break;
    case 1:  // two returns
      add_dirac(1.0, 2 * std::numbers::pi * u(rng));
      add_dirac(0.2 + 0.6 * u(rng), 2 * std::numbers::pi * u(rng));
      break;
    case 2:  // three returns
      for (int k = 0; k < 3; ++k) add_dirac(0.3 + 0.7 * u(rng), 2 * std::numbers::pi * u(rng));
      break;
    case 3: {  // smooth: wrapped Gaussian of width 0.3..1.3 rad
      const double mu = 2 * std::numbers::pi * u(rng), w = 0.3 + u(rng);
      for (int j = 0; j <= m; ++j) b[j] += std::polar(std::exp(-0.5 * w * w * j * j), j * mu);
      break;
    }
    default: {  // direct return + interreflection tail behind it (corner-like)
      const double phi = 2 * std::numbers::pi * u(rng), tail = 0.2 + 0.6 * u(rng);
      add_dirac(1.0, phi);
      for (int k = 1; k <= 30; ++k) add_dirac(tail / 30.0, phi + 0.03 * k);
      break;
    }
  }
  std::vector<Cf> bf(m + 1);
  for (int j = 0; j <= m; ++j)
    bf[j] =
        Cf(float(b[j].real() + (j ? noise(rng) : 0.0)), j ? float(b[j].imag() + noise(rng)) : 0.f);
  if (biased) bias<float>(std::span<Cf>(bf), 4e-3f, BiasMode::raise_b0);
  return bf;
}

TEST(AdaptiveScreen, TraceBoundIsBelowTheSmallestEigenvalue) {
  std::mt19937 rng(5);
  for (int n = 3; n <= kMaxSize; ++n) {
    for (int trial = 0; trial < 200; ++trial) {
      const auto b = make_pixel(n - 1, trial, rng, 0.01, true);
      const auto lev = levinson_shifted<float>(std::span<const Cf>(b), 0.0f);
      ASSERT_TRUE(lev.positive_definite);
      float trace = 0;
      for (int k = 0; k < n; ++k) trace += lev.predictor_norm2[k] / lev.prediction_error[k];
      const auto eig = min_eigen<float>(std::span<const Cf>(b));
      EXPECT_LE(1.0f / trace, eig.lambda * (1 + 1e-4f) + 1e-6f) << n << " " << trial;
      EXPECT_GE(lev.prediction_error[n - 1], eig.lambda * (1 - 1e-4f) - 1e-6f);  // U ≥ λ_min
    }
  }
}

TEST(AdaptiveScreen, NeverSendsAPixelSelectModelWouldKeep) {
  // Soundness (the screen's decision equals select_model's wherever it decides) and usefulness
  // (it decides a fair share of the smooth / tail pixels, which is where the time goes).
  std::mt19937 rng(2026);
  for (int m = 2; m <= kMaxOrder; ++m) {
    for (int k_max = 1; k_max < m; ++k_max) {
      for (double sigma : {1e-3, 1e-2, 5e-2}) {
        for (bool biased : {false, true}) {
          const int count = 500;
          std::vector<std::vector<Cf>> pixels;
          for (int p = 0; p < count; ++p) pixels.push_back(make_pixel(m, p, rng, sigma, biased));
          std::array<std::vector<float>, kMaxSize> re, im;
          std::array<std::span<const float>, kMaxSize> rs{}, is{};
          for (int j = 0; j <= m; ++j) {
            for (const auto& px : pixels) {
              re[j].push_back(px[j].real());
              im[j].push_back(px[j].imag());
            }
            rs[j] = re[j];
            is[j] = im[j];
          }
          std::vector<MeseModel<float>> models(count);
          ASSERT_TRUE(mese_prepare_batch(m, rs, is, models));
          std::vector<std::uint8_t> to_mese(count);
          AdaptiveScreenOptions options{.m = m, .max_sparse_returns = k_max};
          options.noise_sigma = float(sigma * std::numbers::sqrt2);  // per complex moment
          ASSERT_TRUE(adaptive_screen(options, rs, is, models, to_mese));
          ModelSelectionOptions<float> select;
          select.noise_sigma = options.noise_sigma;
          int screened = 0, mese_bound = 0, smooth = 0, smooth_screened = 0;
          for (int p = 0; p < count; ++p) {
            const auto d = select_model<float>(std::span<const Cf>(pixels[p]), select);
            const bool to_mese_full = d.model == SceneModel::diffuse ||
                                      (d.model == SceneModel::sparse && d.returns > k_max);
            mese_bound += to_mese_full;
            if (to_mese[p]) {
              ++screened;
              EXPECT_TRUE(to_mese_full)
                  << "m " << m << " K_max " << k_max << " σ " << sigma << " biased " << biased
                  << " pixel " << p << " model " << to_string(d.model) << " K " << d.returns;
              EXPECT_EQ(d.status, PixelStatus::ok) << p;
            }
            if (p % 5 >= 3) {
              ++smooth;
              smooth_screened += to_mese[p];
            }
          }
          std::printf(
              "m %d K_max %d sigma %.0e biased %d: screened %d of %d MESE-bound (%d px); "
              "smooth/tail %d of %d\n",
              m, k_max, sigma, int(biased), screened, mese_bound, count, smooth_screened, smooth);
          if (m == 3 && k_max == 1 && sigma <= 1e-2) {
            EXPECT_GT(smooth_screened, smooth / 2);
          }
        }
      }
    }
  }
}

TEST(AdaptiveScreen, DecisionsDoNotDependOnTheSpanAndBadPixelsAreNeverScreened) {
  // The K_max = 1 screen runs in chunks of 64 pixels (its vectorised loop): a pixel's decision
  // must not depend on where the span starts or ends (spans of 1, 63 / 64 / 65-pixel splits), with
  // im[0] empty as BatchSolver passes it; non-finite, non-positive or overflowing pixels are
  // never screened.
  std::mt19937 rng(9);
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  const float kInf = std::numeric_limits<float>::infinity();
  for (int m = 2; m <= 4; ++m) {
    const int count = 129;
    std::vector<std::vector<Cf>> pixels;
    for (int p = 0; p < count; ++p) pixels.push_back(make_pixel(m, p, rng, 1e-3, true));
    const std::vector<int> bad = {5, 63, 64, 65, 100, 128};
    pixels[5][1] = Cf(kNaN, 0.0f);
    pixels[63][m] = Cf(0.0f, kInf);
    pixels[64][0] = Cf(-1.0f, 0.0f);
    pixels[65][0] = Cf(0.0f, 0.0f);
    for (int j = 0; j <= m; ++j) pixels[100][j] *= 1e30f;  // |b_j|² overflows
    pixels[128][0] = Cf(kInf, 0.0f);
    std::array<std::vector<float>, kMaxSize> re, im;
    std::array<std::span<const float>, kMaxSize> rs{}, is{};
    for (int j = 0; j <= m; ++j) {
      for (const auto& px : pixels) {
        re[j].push_back(px[j].real());
        if (j > 0) im[j].push_back(px[j].imag());
      }
      rs[j] = re[j];
      is[j] = im[j];  // is[0] stays empty
    }
    std::vector<MeseModel<float>> models(count);
    for (int p = 0; p < count; ++p) models[p] = mese_prepare<float>(pixels[p]);
    const AdaptiveScreenOptions options{.m = m, .max_sparse_returns = 1, .noise_sigma = 1e-3f};
    std::vector<std::uint8_t> whole(count, 7);
    ASSERT_TRUE(adaptive_screen(options, rs, is, models, whole));
    int screened = 0;
    for (int p = 0; p < count; ++p) {
      ASSERT_LE(whole[p], 1) << p;
      screened += whole[p];
    }
    EXPECT_GT(screened, count / 4) << "m " << m;  // the smooth / tail kinds
    for (int p : bad) EXPECT_EQ(whole[p], 0) << "m " << m << " pixel " << p;
    auto screen_part = [&](int begin, int size) {
      std::array<std::span<const float>, kMaxSize> r{}, i{};
      for (int j = 0; j <= m; ++j) {
        r[j] = rs[j].subspan(begin, size);
        if (j > 0) i[j] = is[j].subspan(begin, size);
      }
      std::vector<std::uint8_t> out(size, 7);
      EXPECT_TRUE(adaptive_screen(
          options, r, i, std::span<const MeseModel<float>>(models).subspan(begin, size), out));
      return out;
    };
    for (int p = 0; p < count; ++p) EXPECT_EQ(screen_part(p, 1)[0], whole[p]) << p;
    for (int split : {63, 64, 65}) {
      const auto head = screen_part(0, split), tail = screen_part(split, count - split);
      for (int p = 0; p < count; ++p)
        EXPECT_EQ(p < split ? head[p] : tail[p - split], whole[p]) << split << " " << p;
    }
  }
}

TEST(AdaptiveScreen, KeepsEverythingWhenItCannotDecide) {
  // K_max ≥ m (select_model's own policy) and m = 1: no screening, every pixel runs the full test.
  std::mt19937 rng(1);
  for (int m : {1, 3}) {
    std::array<std::vector<float>, kMaxSize> re, im;
    std::array<std::span<const float>, kMaxSize> rs{}, is{};
    std::vector<std::vector<Cf>> pixels;
    for (int p = 0; p < 50; ++p) pixels.push_back(make_pixel(m, 3, rng, 1e-3, true));
    for (int j = 0; j <= m; ++j) {
      for (const auto& px : pixels) {
        re[j].push_back(px[j].real());
        im[j].push_back(px[j].imag());
      }
      rs[j] = re[j];
      is[j] = im[j];
    }
    std::vector<MeseModel<float>> models(50);
    ASSERT_TRUE(mese_prepare_batch(m, rs, is, models));
    std::vector<std::uint8_t> to_mese(50, 7);
    ASSERT_TRUE(adaptive_screen({.m = m, .max_sparse_returns = m, .noise_sigma = 1e-3f}, rs, is,
                                models, to_mese));
    for (auto v : to_mese) EXPECT_EQ(v, 0);
  }
  // Inconsistent spans: refused, nothing written.
  std::array<std::span<const float>, kMaxSize> rs{}, is{};
  std::vector<MeseModel<float>> models(3);
  std::vector<std::uint8_t> to_mese(3, 7);
  EXPECT_FALSE(adaptive_screen({.m = 3, .max_sparse_returns = 1}, rs, is, models, to_mese));
  EXPECT_EQ(to_mese[0], 7);
}

}  // namespace
}  // namespace tofpipe::core
