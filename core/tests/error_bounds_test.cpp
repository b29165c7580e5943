// Bounds on the Poisson-smoothed density (seed 000, Sec. 5.2; Karlsson & Georgiou 2013) against
// a brute-force linear program over discretized densities, ground truth and the MESE.
#include "tofpipe/core/error_bounds.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "mese_test_support.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using testing::Cd;
using testing::kTau;

/// Pixels b[0..m] as the structure-of-arrays spans smoothed_confidence_batch takes.
struct SoaPixels {
  SoaPixels(const std::vector<std::vector<Complex<float>>>& pixels, int m) {
    for (int j = 0; j <= m; ++j) {
      for (const auto& b : pixels) {
        re[j].push_back(b[j].real());
        im[j].push_back(b[j].imag());
      }
      re_spans[j] = re[j];
      im_spans[j] = im[j];
    }
  }
  SoaPixels(const SoaPixels&) = delete;
  std::array<std::vector<float>, kMaxSize> re, im;
  std::array<std::span<const float>, kMaxSize> re_spans{}, im_spans{};
};

/// Dense two-phase simplex (Bland's rule): max cᵀw s.t. A w = rhs, w ≥ 0. Returns false if
/// infeasible. Small problems only (test code).
bool simplex_max(std::vector<std::vector<double>> a, std::vector<double> rhs,
                 const std::vector<double>& cost, double& optimum) {
  const int rows = static_cast<int>(a.size());
  const int vars = static_cast<int>(cost.size());
  for (int i = 0; i < rows; ++i)
    if (rhs[i] < 0) {
      for (double& x : a[i]) x = -x;
      rhs[i] = -rhs[i];
    }
  // Tableau columns: vars, rows artificials, rhs.
  const int cols = vars + rows + 1;
  std::vector<std::vector<double>> t(rows + 1, std::vector<double>(cols, 0.0));
  std::vector<int> basis(rows);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < vars; ++j) t[i][j] = a[i][j];
    t[i][vars + i] = 1;
    t[i][cols - 1] = rhs[i];
    basis[i] = vars + i;
  }
  auto pivot = [&](int pr, int pc) {
    const double p = t[pr][pc];
    for (double& x : t[pr]) x /= p;
    for (int i = 0; i <= rows; ++i)
      if (i != pr && t[i][pc] != 0) {
        const double f = t[i][pc];
        for (int j = 0; j < cols; ++j) t[i][j] -= f * t[pr][j];
      }
    basis[pr] = pc;
  };
  auto run = [&](int allowed_cols) {
    for (int iter = 0; iter < 100000; ++iter) {
      int pc = -1;
      for (int j = 0; j < allowed_cols; ++j)
        if (t[rows][j] < -1e-12) {
          pc = j;
          break;
        }
      if (pc < 0) return true;
      int pr = -1;
      double best = 0;
      for (int i = 0; i < rows; ++i)
        if (t[i][pc] > 1e-12) {
          const double ratio = t[i][cols - 1] / t[i][pc];
          if (pr < 0 || ratio < best - 1e-15 ||
              (std::abs(ratio - best) <= 1e-15 && basis[i] < basis[pr])) {
            pr = i;
            best = ratio;
          }
        }
      if (pr < 0) return false;  // unbounded
      pivot(pr, pc);
    }
    return false;
  };
  // Phase I: minimise the sum of artificials (objective row = −Σ rows).
  for (int j = 0; j < cols; ++j) {
    double s = 0;
    for (int i = 0; i < rows; ++i)
      if (j < vars || j == cols - 1) s += t[i][j];
    t[rows][j] = j < vars ? -s : (j == cols - 1 ? -s : 0.0);
  }
  if (!run(vars + rows)) return false;
  if (-t[rows][cols - 1] > 1e-9 * (1 + std::abs(rhs[0]))) return false;  // infeasible
  // Drive artificials out of the basis where possible.
  for (int i = 0; i < rows; ++i)
    if (basis[i] >= vars)
      for (int j = 0; j < vars; ++j)
        if (std::abs(t[i][j]) > 1e-9) {
          pivot(i, j);
          break;
        }
  // Phase II objective: maximise cᵀw ⇔ reduced costs of −c.
  for (int j = 0; j < cols; ++j) t[rows][j] = j < vars ? -cost[j] : 0.0;
  for (int i = 0; i < rows; ++i) {
    const int bj = basis[i];
    if (bj < vars && cost[bj] != 0)
      for (int j = 0; j < cols; ++j) t[rows][j] += cost[bj] * t[i][j];
  }
  if (!run(vars)) return false;
  optimum = t[rows][cols - 1];
  return true;
}

/// A measure on the grid φ_n = 2π n / N: sparse returns on grid points plus a discrete uniform
/// part.
struct GridMeasure {
  std::vector<double> weight;  // N
  std::vector<Cd> moments(int m) const {
    const int n = static_cast<int>(weight.size());
    std::vector<Cd> b(m + 1, Cd(0));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= m; ++j) b[j] += weight[i] * std::polar(1.0, j * kTau * i / n);
    b[0] = Cd(b[0].real(), 0);
    return b;
  }
  double smoothed(double r, double theta) const {
    const int n = static_cast<int>(weight.size());
    double s = 0;
    for (int i = 0; i < n; ++i) s += weight[i] * poisson_kernel(r, theta - kTau * i / n);
    return s;
  }
};

GridMeasure random_grid_measure(std::mt19937_64& rng, int n, int returns, double uniform_mass) {
  GridMeasure g;
  g.weight.assign(n, uniform_mass / n);
  std::uniform_int_distribution<int> where(0, n - 1);
  std::uniform_real_distribution<double> w(0.2, 1.0);
  for (int k = 0; k < returns; ++k) g.weight[where(rng)] += w(rng);
  return g;
}

/// LP optimum of Σ w_n P_r(θ − φ_n) over w ≥ 0 on the grid with the moment constraints of b.
bool lp_bound(const std::vector<Cd>& b, int n, double r, double theta, bool maximise,
              double& value) {
  const int m = static_cast<int>(b.size()) - 1;
  std::vector<std::vector<double>> a;
  std::vector<double> rhs;
  std::vector<double> row(n);
  for (int i = 0; i < n; ++i) row[i] = 1;
  a.push_back(row);
  rhs.push_back(b[0].real());
  for (int j = 1; j <= m; ++j) {
    for (int i = 0; i < n; ++i) row[i] = std::cos(j * kTau * i / n);
    a.push_back(row);
    rhs.push_back(b[j].real());
    for (int i = 0; i < n; ++i) row[i] = std::sin(j * kTau * i / n);
    a.push_back(row);
    rhs.push_back(b[j].imag());
  }
  std::vector<double> cost(n);
  for (int i = 0; i < n; ++i)
    cost[i] = (maximise ? 1 : -1) * poisson_kernel(r, theta - kTau * i / n);
  double opt = 0;
  if (!simplex_max(a, rhs, cost, opt)) return false;
  value = maximise ? opt : -opt;
  return true;
}

TEST(ErrorBoundsTest, PoissonKernelIsNormalised) {
  for (double r : {0.3, 0.9}) {
    const double integral =
        testing::integrate([&](double p) { return poisson_kernel(r, p); }, 0, kTau, {}, 1e-13);
    EXPECT_NEAR(integral, 1.0, 1e-12);
  }
}

// The LP optimum over discretized densities lies inside the closed-form bounds and approaches them.
TEST(ErrorBoundsTest, BoundsContainAndMatchLinearProgram) {
  std::mt19937_64 rng(52);
  const int n = 360;
  double worst_gap = 0, worst_violation = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const int m = 1 + trial % 6;
    const double r = trial % 2 ? 0.6 : 0.85;
    const auto truth = random_grid_measure(rng, n, 1 + trial % m, 0.3);
    const auto b = truth.moments(m);
    const auto model = smoothed_bounds_prepare<double>(b, r);
    ASSERT_EQ(model.status, PixelStatus::ok);
    for (double theta : {0.5, 2.0, 3.7, 5.5}) {
      const auto bounds = smoothed_bounds(model, theta);
      double lp_max = 0, lp_min = 0;
      ASSERT_TRUE(lp_bound(b, n, r, theta, true, lp_max)) << "trial " << trial;
      ASSERT_TRUE(lp_bound(b, n, r, theta, false, lp_min)) << "trial " << trial;
      const double width = bounds.upper - bounds.lower;
      const double scale = b[0].real();
      worst_violation = std::max(
          {worst_violation, (lp_max - bounds.upper) / scale, (bounds.lower - lp_min) / scale});
      EXPECT_LE(lp_max, bounds.upper + 1e-9 * scale) << "m=" << m << " theta=" << theta;
      EXPECT_GE(lp_min, bounds.lower - 1e-9 * scale) << "m=" << m << " theta=" << theta;
      // Sharpness: the discretized optimum comes close (grid spacing 1°).
      const double gap =
          std::max(bounds.upper - lp_max, lp_min - bounds.lower) / std::max(width, 1e-300);
      worst_gap = std::max(worst_gap, gap);
      EXPECT_LE(bounds.upper - lp_max, 0.02 * width + 1e-9 * scale)
          << "m=" << m << " theta=" << theta;
      EXPECT_LE(lp_min - bounds.lower, 0.02 * width + 1e-9 * scale)
          << "m=" << m << " theta=" << theta;
    }
  }
  std::printf("LP vs closed form: worst violation %.3g (x b0), worst gap %.3g of the band width\n",
              worst_violation, worst_gap);
}

// Ground truth (sparse + uniform) and the MESE (which shares the moments) lie inside the bounds.
TEST(ErrorBoundsTest, GroundTruthAndMeseLieInside) {
  std::mt19937_64 rng(53);
  for (int trial = 0; trial < 40; ++trial) {
    const int m = 1 + trial % 8;
    const double r = 0.5 + 0.45 * (trial % 5) / 4.0;
    auto truth = testing::random_sparse(rng, 1 + trial % m, 0.05 + 0.1 * (trial % 3));
    const auto b = truth.moments(m);
    const auto model = smoothed_bounds_prepare<double>(b, r);
    ASSERT_EQ(model.status, PixelStatus::ok);
    const auto mese = mese_prepare<double>(b);
    std::vector<double> lower(64), upper(64);
    ASSERT_TRUE(smoothed_bounds_frame(model, std::span(lower), std::span(upper)));
    for (int i = 0; i < 64; ++i) {
      const double theta = kTau * i / 64;
      double gt = truth.uniform_mass / kTau;
      for (std::size_t k = 0; k < truth.phase.size(); ++k)
        gt += truth.weight[k] * poisson_kernel(r, theta - truth.phase[k]);
      const double tol = 1e-9 * b[0].real();
      EXPECT_GE(gt, lower[i] - tol) << "trial " << trial << " i " << i;
      EXPECT_LE(gt, upper[i] + tol) << "trial " << trial << " i " << i;
      const double smoothed_mese = testing::integrate(
          [&](double p) { return mese_density(mese, p) * poisson_kernel(r, theta - p); }, 0, kTau,
          {truth.phase.begin(), truth.phase.end()}, 1e-12);
      EXPECT_GE(smoothed_mese, lower[i] - 1e-7 * b[0].real()) << "trial " << trial << " i " << i;
      EXPECT_LE(smoothed_mese, upper[i] + 1e-7 * b[0].real()) << "trial " << trial << " i " << i;
      EXPECT_LE(lower[i], upper[i]);
    }
  }
}

// A single return without uniform part is the only density with its moments (Thm. 2): the band
// collapses onto the truth.
TEST(ErrorBoundsTest, BandShrinksForNearlySparseData) {
  testing::SparseResponse truth{{1.0, 4.0}, {1.0, 0.5}, 1e-6};
  const auto b = truth.moments(4);
  const auto model = smoothed_bounds_prepare<double>(b, 0.8);
  ASSERT_EQ(model.status, PixelStatus::ok);
  for (double theta : {0.0, 1.0, 2.5, 4.0}) {
    const auto bounds = smoothed_bounds(model, theta);
    const double gt = truth.uniform_mass / kTau + poisson_kernel(0.8, theta - 1.0) +
                      0.5 * poisson_kernel(0.8, theta - 4.0);
    EXPECT_LT(bounds.upper - bounds.lower, 1e-3 * gt);
    EXPECT_GE(gt, bounds.lower - 1e-9);
    EXPECT_LE(gt, bounds.upper + 1e-9);
  }
  // Float agrees with double on well-conditioned data.
  testing::SparseResponse diffuse{{1.0, 4.0}, {1.0, 0.5}, 0.5};
  const auto bd = diffuse.moments(4);
  std::vector<Complex<float>> bf(bd.begin(), bd.end());
  const auto md = smoothed_bounds_prepare<double>(bd, 0.8);
  const auto mf = smoothed_bounds_prepare<float>(bf, 0.8f);
  ASSERT_EQ(mf.status, PixelStatus::ok);
  for (double theta : {0.3, 2.0, 5.0}) {
    const auto d = smoothed_bounds(md, theta);
    const auto f = smoothed_bounds(mf, static_cast<float>(theta));
    EXPECT_NEAR(f.lower, d.lower, 1e-4 * d.upper);
    EXPECT_NEAR(f.upper, d.upper, 1e-4 * d.upper);
  }
}

TEST(ErrorBoundsTest, InvalidInputGivesTrivialBounds) {
  const std::vector<Cd> bad = {Cd(1, 0), Cd(1.3, 0)};
  const auto model = smoothed_bounds_prepare<double>(bad, 0.5);
  EXPECT_EQ(model.status, PixelStatus::invalid_measurement);
  const auto bounds = smoothed_bounds(model, 1.0);
  EXPECT_NEAR(bounds.lower, (1 - 0.5) / (kTau * 1.5), 1e-15);
  EXPECT_NEAR(bounds.upper, 1.5 / (kTau * 0.5), 1e-15);
  EXPECT_EQ(smoothed_bounds_prepare<double>(bad, 1.0).status, PixelStatus::bad_parameter);
  EXPECT_EQ(smoothed_bounds_prepare<double>(bad, 0.0).status, PixelStatus::bad_parameter);
  const std::vector<Cd> dark = {Cd(0, 0), Cd(0, 0)};
  EXPECT_EQ(smoothed_bounds_prepare<double>(dark, 0.5).status, PixelStatus::no_signal);
  std::vector<double> lo(3), hi(4);
  EXPECT_FALSE(smoothed_bounds_frame(model, std::span(lo), std::span(hi)));
}

TEST(SmoothedBounds, ConfidenceBatchMatchesTheScalarPath) {
  // smoothed_confidence_batch = lower/upper of smoothed_bounds(smoothed_bounds_prepare(b), θ),
  // clamped to [0, 1] (BatchSolver::confidence_at on biased moments), within 1e-3 (float rounding
  // of the radius² difference; measured worst 1.3e-4); the Prop. 1
  // flag equals levinson_shifted's test of B − shift·b₀·I. Pixels: 1–3 Diracs + uniform + noise,
  // biased (ε = 4e-3) or raw (some indefinite), plus dark and non-finite ones; m = 1..8.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  const float r = 0.9f, shift = 4e-3f * (1 - 1e-3f);
  int compared = 0, flagged = 0;
  float worst = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    const int n = 203;  // not a multiple of 16: a partial last pass
    std::vector<std::vector<Complex<float>>> pixels;
    std::vector<float> phase;
    for (int p = 0; p < n; ++p) {
      std::vector<Complex<float>> b(m + 1);
      for (int k = 0; k < 1 + p % 3; ++k) {
        const double w = 0.2 + u(rng), phi = kTau * u(rng);
        for (int j = 0; j <= m; ++j) b[j] += Complex<float>(std::polar(w, j * phi));
      }
      b[0] += float(0.1 * u(rng));
      for (int j = 1; j <= m; ++j) b[j] += Complex<float>(float(noise(rng)), float(noise(rng)));
      if (p % 2 == 0) bias<float>(std::span<Complex<float>>(b), 4e-3f, BiasMode::raise_b0);
      if (p == 5) b[0] = 0.0f;                       // dark
      if (p == 7) b[1] = Complex<float>(NAN, 0.0f);  // not finite
      pixels.push_back(b);
      phase.push_back(float(kTau * u(rng)));
    }
    const SoaPixels soa(pixels, m);
    const auto& rs = soa.re_spans;
    const auto& is = soa.im_spans;
    std::vector<float> confidence(n, -1);
    std::vector<std::uint8_t> not_proven(n, 9);
    ASSERT_TRUE(smoothed_confidence_batch(m, rs, is, phase, r, shift, confidence, not_proven));
    for (int p = 0; p < n; ++p) {
      const auto& b = pixels[p];
      const bool finite = p != 7;
      const bool proven =
          finite && b[0].real() > 0 &&
          levinson_shifted<float>(std::span<const Complex<float>>(b), shift * b[0].real())
              .positive_definite;
      EXPECT_EQ(not_proven[p], proven ? 0 : 1) << "m " << m << " pixel " << p;
      if (!proven) {
        EXPECT_EQ(confidence[p], 0.0f);
        ++flagged;
        continue;
      }
      const auto model = smoothed_bounds_prepare<float>(std::span<const Complex<float>>(b), r);
      float want = 0;
      if (model.status == PixelStatus::ok) {
        const auto bounds = smoothed_bounds<float>(model, phase[p]);
        if (bounds.upper > 0 && bounds.lower >= 0)
          want = std::clamp(bounds.lower / bounds.upper, 0.0f, 1.0f);
      }
      EXPECT_NEAR(confidence[p], want, 1e-3f) << "m " << m << " pixel " << p;
      worst = std::max(worst, std::abs(confidence[p] - want));
      ++compared;
    }
  }
  std::printf("confidence batch vs scalar: %d pixels, worst |diff| %.2e; %d not proven\n", compared,
              worst, flagged);
  EXPECT_GT(compared, 700);
  EXPECT_GT(flagged, 100);  // the raw half has indefinite / unbiased pixels
  // Inconsistent spans: refused.
  std::array<std::span<const float>, kMaxSize> none{};
  std::vector<float> c(3);
  std::vector<std::uint8_t> f(3);
  std::vector<float> ph(3);
  EXPECT_FALSE(smoothed_confidence_batch(2, none, none, ph, r, shift, c, f));
}

/// BatchSolver::confidence_at (batch.cpp) on one pixel: bias unless B − shift·b₀·I is positive
/// definite, then lower/upper of the bounds at θ, clamped to [0, 1].
float reference_confidence(std::vector<Complex<float>> b, float theta, float r, float shift,
                           float relative_bias, BiasMode mode) {
  const std::span<Complex<float>> work(b);
  if (!(work[0].real() > 0.0f)) return 0.0f;
  if (!levinson_shifted<float>(work, shift * work[0].real()).positive_definite)
    bias<float>(work, relative_bias, mode);
  const auto model = smoothed_bounds_prepare<float>(std::span<const Complex<float>>(work), r);
  if (model.status != PixelStatus::ok) return 0.0f;
  const auto bounds = smoothed_bounds<float>(model, theta);
  if (!(bounds.upper > 0.0f) || !(bounds.lower >= 0.0f)) return 0.0f;
  return std::clamp(bounds.lower / bounds.upper, 0.0f, 1.0f);
}

TEST(SmoothedBounds, BiasingConfidenceBatchMatchesConfidenceAt) {
  // The biasing overload = BatchSolver::confidence_at for every pixel (no scalar fallback left).
  // Pixels: random 1–3 Diracs + uniform + noise (half biased, half raw: indefinite, or biased
  // just short of the acceptance), and structured ones: exact Diracs (B singular), the uniform
  // density, a dark pixel, extreme scales (1e-25, 1e25), phases outside [0, 2π) and beyond the
  // vector sin/cos range; m = 1..8, both bias modes. Tolerance: 1e-3 where no biasing is needed
  // (rounding of the bounds, as above; worst seen 3.5e-4); 5e-3 where the pixel is biased —
  // bias_batch runs bias<float>'s eigen iteration in SIMD with other rounding, and bias<float>
  // stops within its eigen tolerance of ε·b₀ (λ_min lands at 0.990–1.000·ε for range_bench's
  // frame), so the two biased moments differ at that level (worst seen 1.3e-3, mean 3e-5).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  const float r = 0.9f, epsilon = 4e-3f, shift = epsilon * (1 - 1e-3f);
  for (const BiasMode mode : {BiasMode::raise_b0, BiasMode::scale_harmonics}) {
    int compared = 0, biased_count = 0;
    float worst_plain = 0, worst_biased = 0;
    double sum_biased = 0;
    for (int m = 1; m <= kMaxOrder; ++m) {
      const int n = 331;  // several bias chunks of 128 and a partial SIMD pass
      std::vector<std::vector<Complex<float>>> pixels;
      std::vector<float> phase;
      for (int p = 0; p < n; ++p) {
        std::vector<Complex<float>> b(m + 1);
        const int kind = p % 11;
        if (kind == 10) {  // structured
          const int which = (p / 11) % 6;
          const double phi = kTau * u(rng);
          for (int j = 0; j <= m; ++j) b[j] = Complex<float>(std::polar(1.0, j * phi));
          if (which == 1) b = std::vector<Complex<float>>(m + 1);  // then uniform below
          if (which <= 1) b[0] += 0.5f;
          if (which == 2) b[0] = 0.0f;  // dark
          const float scale = which == 3 ? 1e-25f : which == 4 ? 1e25f : 1.0f;
          for (auto& z : b) z *= scale;
        } else {
          for (int k = 0; k < 1 + p % 3; ++k) {
            const double w = 0.2 + u(rng), phi = kTau * u(rng);
            for (int j = 0; j <= m; ++j) b[j] += Complex<float>(std::polar(w, j * phi));
          }
          b[0] += float(0.1 * u(rng));
          for (int j = 1; j <= m; ++j) b[j] += Complex<float>(float(noise(rng)), float(noise(rng)));
          // Biased, or biased slightly short of the acceptance test, or raw.
          if (kind % 3 == 0) bias<float>(std::span<Complex<float>>(b), epsilon, BiasMode::raise_b0);
          if (kind % 3 == 1)
            bias<float>(std::span<Complex<float>>(b), epsilon * 0.99f, BiasMode::raise_b0);
        }
        pixels.push_back(b);
        float theta = float(kTau * u(rng));
        if (p % 13 == 0) theta -= 20.0f;
        if (p % 97 == 0) theta = 1e4f;  // beyond lane_sincos's range: libm pass
        phase.push_back(theta);
      }
      const SoaPixels soa(pixels, m);
      const auto& rs = soa.re_spans;
      const auto& is = soa.im_spans;
      std::vector<float> confidence(n, -1);
      std::vector<std::uint8_t> biased(n, 9);
      ASSERT_TRUE(smoothed_confidence_batch(m, rs, is, phase, r, shift,
                                            ConfidenceBiasing{epsilon, mode}, confidence, biased));
      for (int p = 0; p < n; ++p) {
        const auto& b = pixels[p];
        const bool needs_bias =
            b[0].real() > 0 &&
            !levinson_shifted<float>(std::span<const Complex<float>>(b), shift * b[0].real())
                 .positive_definite;
        EXPECT_EQ(biased[p], needs_bias ? 1 : 0) << "m " << m << " pixel " << p;
        const float want = reference_confidence(b, phase[p], r, shift, epsilon, mode);
        const float diff = std::abs(confidence[p] - want);
        EXPECT_GE(confidence[p], 0.0f);
        EXPECT_LE(confidence[p], 1.0f);
        EXPECT_NEAR(confidence[p], want, needs_bias ? 5e-3f : 1e-3f)
            << "m " << m << " pixel " << p << (needs_bias ? " (biased)" : "");
        if (needs_bias) {
          worst_biased = std::max(worst_biased, diff);
          sum_biased += diff;
          ++biased_count;
        } else {
          worst_plain = std::max(worst_plain, diff);
        }
        ++compared;
      }
    }
    std::printf(
        "biasing confidence batch vs confidence_at (%s): %d pixels, worst |diff| %.2e; "
        "%d biased here: worst %.2e, mean %.2e\n",
        mode == BiasMode::raise_b0 ? "raise_b0" : "scale_harmonics", compared, worst_plain,
        biased_count, worst_biased, sum_biased / std::max(biased_count, 1));
    EXPECT_GT(biased_count, 500);
  }
  std::array<std::span<const float>, kMaxSize> none{};
  std::vector<float> c(3), ph(3);
  std::vector<std::uint8_t> f(3);
  EXPECT_FALSE(smoothed_confidence_batch(2, none, none, ph, r, shift, ConfidenceBiasing{}, c, f));
  EXPECT_FALSE(smoothed_confidence_batch(0, none, none, ph, r, shift, ConfidenceBiasing{}, c, f));
}

}  // namespace
}  // namespace tofpipe::core
