// pisarenko_fast_batch / pisarenko_range_fast_batch (docs/conventions.md Sec. 6b) against the
// per-pixel pisarenko_fast / pisarenko_range_fast (same algorithm; lanes round differently only by
// FMA contraction) and against pisarenko<double> (seed 000, Theorem 2: K ≤ m Diracs are exact).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "mese_test_support.hpp"
#include "toeplitz_reference.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/pisarenko_fast.hpp"

namespace tofpipe::core {
namespace {

using testing::kTau;
using Cf = Complex<float>;

/// SoA copy of AoS pixels of one order (the batch input layout).
struct Soa {
  std::array<std::vector<float>, kMaxSize> re, im;
  explicit Soa(const std::vector<std::vector<Cf>>& pixels) {
    const int size = static_cast<int>(pixels.front().size());
    for (int j = 0; j < size; ++j) {
      for (const auto& b : pixels) {
        re[j].push_back(b[j].real());
        im[j].push_back(b[j].imag());
      }
    }
  }
  std::array<std::span<const float>, kMaxSize> re_spans() const {
    std::array<std::span<const float>, kMaxSize> s{};
    for (int j = 0; j < kMaxSize; ++j) s[j] = re[j];
    return s;
  }
  std::array<std::span<const float>, kMaxSize> im_spans() const {
    std::array<std::span<const float>, kMaxSize> s{};
    for (int j = 0; j < kMaxSize; ++j) s[j] = im[j];
    return s;
  }
};

float circular_distance(float a, float b) {
  return std::abs(std::remainder(a - b, float(kTau)));
}

/// Noisy sparse pixels: 1..m returns (weights 0.2..1), 0–30 % uniform, σ = 10⁻³ b₀ noise.
std::vector<std::vector<Cf>> noisy_pixels(int m, int count, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> returns(1, m);
  std::uniform_real_distribution<double> uniform(0.0, 0.3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<std::vector<Cf>> pixels;
  for (int p = 0; p < count; ++p) {
    const auto truth = testing::random_sparse(rng, returns(rng), uniform(rng));
    const auto b = truth.moments(m);
    const double sigma = 1e-3 * b[0].real();
    std::vector<Cf> bf(m + 1);
    for (int j = 0; j <= m; ++j) {
      const double re = b[j].real() + (j > 0 ? sigma * noise(rng) : 0.0);
      const double im = j > 0 ? b[j].imag() + sigma * noise(rng) : 0.0;
      bf[j] = Cf(float(re), float(im));
    }
    pixels.push_back(bf);
  }
  return pixels;
}

struct Agreement {
  int pixels = 0;
  int scalar_path = 0;
  int status_or_count_differs = 0;
  float worst_phase = 0;   // [rad]
  float worst_weight = 0;  // relative to b₀
  int beyond_1e5 = 0;      // pixels with a phase or weight/b₀ difference above 10⁻⁵
};

Agreement compare_with_scalar(int m, const std::vector<std::vector<Cf>>& pixels,
                              const PisarenkoOptions<float>& options) {
  const Soa soa(pixels);
  std::vector<PisarenkoResult<float>> batch(pixels.size());
  Agreement a;
  a.pixels = static_cast<int>(pixels.size());
  a.scalar_path = pisarenko_fast_batch(m, soa.re_spans(), soa.im_spans(), batch, options);
  for (std::size_t p = 0; p < pixels.size(); ++p) {
    const PisarenkoResult<float> one = pisarenko_fast(pixels[p], options);
    const PisarenkoResult<float>& lane = batch[p];
    EXPECT_TRUE(std::isfinite(lane.uniform_lambda) && std::isfinite(lane.residual));
    if (one.status != lane.status || one.count != lane.count) {
      ++a.status_or_count_differs;
      continue;
    }
    const float b0 = std::max(pixels[p][0].real(), 1e-30f);
    float pixel_worst = 0;
    for (int k = 0; k < one.count; ++k) {
      const float phase = circular_distance(one.phase[k], lane.phase[k]);
      const float weight = std::abs(one.weight[k] - lane.weight[k]) / b0;
      a.worst_phase = std::max(a.worst_phase, phase);
      a.worst_weight = std::max(a.worst_weight, weight);
      pixel_worst = std::max({pixel_worst, phase, weight});
    }
    a.beyond_1e5 += pixel_worst > 1e-5f;
  }
  return a;
}

TEST(PisarenkoBatch, EqualsPerPixelFastPathOnNoisyPixels) {
  std::mt19937_64 rng(20261212);
  int total = 0, scalar = 0, differs = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    const auto pixels = noisy_pixels(m, 1300, rng);
    const Agreement a = compare_with_scalar(m, pixels, pisarenko_fast_default_options());
    std::printf(
        "m=%d: %d px, scalar path %d, status/count differ %d, worst phase %.2e rad, "
        "worst weight %.2e b0, beyond 1e-5: %d\n",
        m, a.pixels, a.scalar_path, a.status_or_count_differs, a.worst_phase, a.worst_weight,
        a.beyond_1e5);
    total += a.pixels;
    scalar += a.scalar_path;
    differs += a.status_or_count_differs;
    // Same algorithm and order of operations: only FMA contraction rounds differently. Noisy
    // pixels with fewer returns than m are ill-conditioned in float: pisarenko_fast itself moves
    // by up to 1.2·10⁻³ rad when b₁ changes by one ulp (47 % of these m = 3 pixels by > 10⁻⁵;
    // measured 2026-12-12), so the bound is Sec. 6a's float-vs-double agreement bound, 2·10⁻³ rad,
    // and most pixels must agree to 10⁻⁵.
    EXPECT_LE(a.worst_phase, 2e-3f) << "m = " << m;
    EXPECT_LE(a.worst_weight, 5e-3f) << "m = " << m;
    EXPECT_LE(a.beyond_1e5, a.pixels / 4) << "m = " << m;
    EXPECT_LE(a.status_or_count_differs, a.pixels / 200) << "m = " << m;  // ≤ 0.5 %
    if (m >= 4) {
      EXPECT_EQ(a.scalar_path, a.pixels);  // m ≥ 4 is the per-pixel path
    } else {
      EXPECT_LT(a.scalar_path, a.pixels / 4) << "lanes must carry most pixels";
    }
  }
  EXPECT_GE(total, 10000);
  std::printf("all: %d px, scalar path %d, status/count differ %d\n", total, scalar, differs);
}

TEST(PisarenkoBatch, FreeUniformAndMorePolishingEqualPerPixel) {
  std::mt19937_64 rng(7);
  PisarenkoOptions<float> options = pisarenko_fast_default_options();
  options.free_uniform = true;
  options.refine_iterations = 3;
  for (int m = 1; m <= 3; ++m) {
    const Agreement a = compare_with_scalar(m, noisy_pixels(m, 500, rng), options);
    EXPECT_LE(a.worst_phase, 2e-3f) << "m = " << m;  // bound as above
    EXPECT_LE(a.worst_weight, 5e-3f) << "m = " << m;
    EXPECT_LE(a.beyond_1e5, a.pixels / 4) << "m = " << m;
    EXPECT_LE(a.status_or_count_differs, a.pixels / 100) << "m = " << m;
  }
}

TEST(PisarenkoBatch, AgreesWithDoubleReferenceLikeTheScalarFastPath) {
  // Against pisarenko<double>: the batch must agree as often as pisarenko_fast itself does (same
  // status and count, phases ≤ 2·10⁻³ rad: docs/conventions.md Sec. 6a's agreement bound).
  std::mt19937_64 rng(99);
  for (int m = 1; m <= kMaxOrder; ++m) {
    const auto pixels = noisy_pixels(m, 1300, rng);
    const Soa soa(pixels);
    std::vector<PisarenkoResult<float>> batch(pixels.size());
    pisarenko_fast_batch(m, soa.re_spans(), soa.im_spans(), batch);
    int batch_agrees = 0, scalar_agrees = 0;
    for (std::size_t p = 0; p < pixels.size(); ++p) {
      std::vector<Complex<double>> bd(pixels[p].begin(), pixels[p].end());
      const PisarenkoResult<double> ref = pisarenko<double>(bd);
      const auto agrees = [&](const PisarenkoResult<float>& r) {
        if (r.status != ref.status || r.count != ref.count) return false;
        for (int k = 0; k < r.count; ++k)
          if (circular_distance(r.phase[k], float(ref.phase[k])) > 2e-3f) return false;
        return true;
      };
      batch_agrees += agrees(batch[p]);
      scalar_agrees += agrees(pisarenko_fast(pixels[p]));
    }
    EXPECT_GE(batch_agrees, scalar_agrees - int(pixels.size()) / 200) << "m = " << m;
    EXPECT_GE(batch_agrees, int(pixels.size()) * 8 / 10) << "m = " << m;
  }
}

TEST(PisarenkoBatch, ExactDiracsAreRecovered) {
  // Theorem 2 (seed 000): K ≤ m Diracs, noise-free, are the exact Pisarenko solution.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> weight(0.2, 1.0);
  std::uniform_real_distribution<double> start(0.0, kTau);
  for (int m = 1; m <= kMaxOrder; ++m) {
    std::vector<std::vector<Cf>> pixels;
    std::vector<std::vector<double>> phases, weights;
    for (int p = 0; p < 200; ++p) {
      const int k_count = 1 + p % m;
      std::vector<double> ph, w;
      const double first = start(rng);
      for (int k = 0; k < k_count; ++k) {
        ph.push_back(std::fmod(first + k * kTau / k_count, kTau));  // well separated
        w.push_back(weight(rng));
      }
      const auto b = testing::sparse_moments(m, ph, w, 0.05);
      std::vector<Cf> bf;
      for (const auto& z : b) bf.emplace_back(float(z.real()), float(z.imag()));
      pixels.push_back(bf);
      std::sort(ph.begin(), ph.end());
      phases.push_back(ph);
      std::vector<double> wsorted;
      for (double x : ph) {
        for (int k = 0; k < k_count; ++k)
          if (std::abs(std::fmod(first + k * kTau / k_count, kTau) - x) < 1e-12)
            wsorted.push_back(w[k]);
      }
      weights.push_back(wsorted);
    }
    const Soa soa(pixels);
    std::vector<PisarenkoResult<float>> batch(pixels.size());
    pisarenko_fast_batch(m, soa.re_spans(), soa.im_spans(), batch);
    for (std::size_t p = 0; p < pixels.size(); ++p) {
      const auto& r = batch[p];
      const int k_count = static_cast<int>(phases[p].size());
      ASSERT_EQ(r.count, k_count) << "m = " << m << " pixel " << p;
      for (int k = 0; k < k_count; ++k) {
        EXPECT_LE(circular_distance(r.phase[k], float(phases[p][k])), 1e-4f) << "m = " << m;
        EXPECT_NEAR(r.weight[k], weights[p][k], 1e-4) << "m = " << m;
      }
    }
  }
}

TEST(PisarenkoBatch, GarbageNeverNaNAndStatusesEqualPerPixel) {
  std::mt19937 rng(5);
  for (int m = 1; m <= kMaxOrder; ++m) {
    std::vector<std::vector<Cf>> pixels;
    for (int p = 0; p < 300; ++p) {
      auto g = testing::garbage<float>(rng, m);
      std::vector<Cf> b(g.begin(), g.end());
      if (p % 7 == 0) b[p % (m + 1)] = Cf(std::nanf(""), 0.0f);
      if (p % 11 == 0) b[0] = Cf(0.0f, 0.0f);
      if (p % 13 == 0) b[m] = Cf(3e38f, -3e38f);
      if (p % 17 == 0) b[0] = Cf(std::numeric_limits<float>::infinity(), 0.0f);
      pixels.push_back(b);
    }
    const Soa soa(pixels);
    std::vector<PisarenkoResult<float>> batch(pixels.size());
    std::vector<PisarenkoRange<float>> ranges(pixels.size());
    pisarenko_range_fast_batch(m, soa.re_spans(), soa.im_spans(), batch, ranges);
    for (std::size_t p = 0; p < pixels.size(); ++p) {
      const auto& r = batch[p];
      EXPECT_TRUE(std::isfinite(r.uniform_lambda) && std::isfinite(r.residual) &&
                  std::isfinite(r.scale));
      for (int k = 0; k < r.count; ++k)
        EXPECT_TRUE(std::isfinite(r.phase[k]) && std::isfinite(r.weight[k]));
      EXPECT_TRUE(std::isfinite(ranges[p].range_m) && std::isfinite(ranges[p].direct) &&
                  std::isfinite(ranges[p].indirect));
      const auto one = pisarenko_range_fast(pixels[p]);
      EXPECT_EQ(ranges[p].status, one.status) << "m = " << m << " pixel " << p;
    }
  }
}

TEST(PisarenkoBatch, RangeEqualsPerPixelRange) {
  std::mt19937_64 rng(11);
  const PisarenkoRangeOptions options{.relative_threshold = 0.1, .base_frequency_hz = 20e6};
  for (int m : {2, 3, 5}) {
    const auto pixels = noisy_pixels(m, 800, rng);
    const Soa soa(pixels);
    std::vector<PisarenkoResult<float>> fits(pixels.size());
    std::vector<PisarenkoRange<float>> ranges(pixels.size());
    ASSERT_GE(pisarenko_range_fast_batch(m, soa.re_spans(), soa.im_spans(), fits, ranges, options),
              0);
    int differs = 0;
    for (std::size_t p = 0; p < pixels.size(); ++p) {
      const auto one = pisarenko_range_fast(pixels[p], options);
      if (one.status != ranges[p].status) {
        ++differs;
        continue;
      }
      EXPECT_LE(circular_distance(one.phase_rad, ranges[p].phase_rad), 2e-3f);  // as above
      EXPECT_NEAR(one.direct, ranges[p].direct, 5e-3 * pixels[p][0].real());
    }
    EXPECT_LE(differs, int(pixels.size()) / 200) << "m = " << m;
  }
}

TEST(PisarenkoBatch, ShortSpansAreRefused) {
  std::array<std::vector<float>, kMaxSize> data;
  std::array<std::span<const float>, kMaxSize> re{}, im{};
  for (int j = 0; j <= 3; ++j) {
    data[j].assign(4, 0.5f);
    re[j] = data[j];
    if (j > 0) im[j] = std::span<const float>(data[j]).first(3);
  }
  std::vector<PisarenkoResult<float>> out(4);
  EXPECT_EQ(pisarenko_fast_batch(3, re, im, out), -1);
}

}  // namespace
}  // namespace tofpipe::core
