// Known-answer tests of the bench metrics (bench/suite/include/tofpipe/bench/metrics.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "tofpipe/bench/metrics.hpp"
#include "tofpipe/core/conventions.hpp"

namespace {

using namespace tofpipe::bench;
constexpr double kTwoPi = 2 * std::numbers::pi;

TEST(ErrorStats, FixedVector) {
  // |errors| 5 mm, 15 mm, 3 cm, 20 cm: worked by hand.
  const std::vector<float> e = {0.03f, 0.005f, 0.2f, 0.015f};
  const ErrorStats s = error_stats(e);
  EXPECT_EQ(s.pixels, 4u);
  EXPECT_NEAR(s.mae_m, (0.005 + 0.015 + 0.03 + 0.2) / 4, 1e-7);
  EXPECT_NEAR(s.median_m, (0.015 + 0.03) / 2, 1e-7);  // even n: mean of the middle two
  EXPECT_NEAR(s.rmse_m, std::sqrt((0.005 * 0.005 + 0.015 * 0.015 + 0.03 * 0.03 + 0.2 * 0.2) / 4),
              1e-7);
  EXPECT_DOUBLE_EQ(s.within_1cm, 0.25);
  EXPECT_DOUBLE_EQ(s.within_2cm, 0.5);
  EXPECT_DOUBLE_EQ(s.within_5cm, 0.75);
  EXPECT_DOUBLE_EQ(s.outlier_10cm, 0.25);
  const ErrorStats odd = error_stats(std::vector<float>{0.3f, 0.1f, 0.2f});
  EXPECT_FLOAT_EQ(float(odd.median_m), 0.2f);
  EXPECT_EQ(error_stats({}).pixels, 0u);
}

TEST(ErrorQuantiles, Type7Interpolation) {
  const std::vector<float> e = {5, 1, 4, 2, 3};
  const auto q = error_quantiles(e, 100);
  ASSERT_EQ(q.size(), 101u);
  EXPECT_DOUBLE_EQ(q[0], 1);
  EXPECT_DOUBLE_EQ(q[25], 2);
  EXPECT_DOUBLE_EQ(q[50], 3);
  EXPECT_NEAR(q[10], 1.4, 1e-12);  // h = 4·0.1 = 0.4 between 1 and 2
  EXPECT_DOUBLE_EQ(q[100], 5);
  EXPECT_TRUE(error_quantiles({}).empty());
}

TEST(Crlb, ClosedForm) {
  // m = 1: std(φ) = 1/(√2·snr); m = 3: Σj² = 14.
  const double f = 20e6, k = tofpipe::core::kSpeedOfLight / (4 * std::numbers::pi * f);
  EXPECT_NEAR(crlb_range_m(100, f, 1), k / (std::sqrt(2.0) * 100), 1e-15);
  EXPECT_NEAR(crlb_range_m(50, f, 3), k / std::sqrt(2.0 * 2500 * 14), 1e-15);
  // Noise twice as large on harmonic 2: its information drops by 4.
  const std::vector<double> ratio = {1.0, 0.5};
  EXPECT_NEAR(crlb_range_m(10, f, ratio), k / std::sqrt(2.0 * 100 * (1 + 4 * 0.25)), 1e-15);
}

// Monte-Carlo: the maximum-likelihood phase of b_j = a e^{ijφ} + n_j (circular complex Gaussian,
// E|n_j|² = σ²) — argmax_φ Re Σ_j b_j e^{−ijφ}, Newton-refined from arg b_1 — reaches the bound at
// high SNR (the ML estimator is asymptotically efficient).
TEST(Crlb, MonteCarloMaximumLikelihoodReachesTheBound) {
  const double f = 23e6, k = tofpipe::core::kSpeedOfLight / (4 * std::numbers::pi * f);
  std::mt19937_64 rng(7);
  for (int m : {1, 4, 8}) {
    const double snr = 200, a = 1.0, sigma = a / snr, phi0 = 1.234;
    std::normal_distribution<double> noise(0.0, sigma / std::numbers::sqrt2);
    const int trials = 20000;
    double sum2 = 0;
    for (int t = 0; t < trials; ++t) {
      std::vector<std::complex<double>> b(m + 1);
      for (int j = 1; j <= m; ++j)
        b[j] = std::polar(a, j * phi0) + std::complex<double>(noise(rng), noise(rng));
      double phi = std::arg(b[1]);
      for (int it = 0; it < 20; ++it) {  // Newton on L(φ) = Re Σ b_j e^{−ijφ}
        double d1 = 0, d2 = 0;
        for (int j = 1; j <= m; ++j) {
          const std::complex<double> z = b[j] * std::polar(1.0, -j * phi);
          d1 += j * z.imag();
          d2 -= double(j) * j * z.real();
        }
        phi -= d1 / d2;
      }
      const double err = std::remainder(phi - phi0, kTwoPi) * k;
      sum2 += err * err;
    }
    const double measured = std::sqrt(sum2 / trials), bound = crlb_range_m(snr, f, m);
    EXPECT_GT(measured, 0.97 * bound) << "m " << m;  // no estimator beats it (MC spread ~1 %)
    EXPECT_LT(measured, 1.05 * bound) << "m " << m;  // ML reaches it at SNR 200
  }
}

TEST(Kolmogorov, DiracAgainstUniform) {
  PhaseDistribution atom, uniform;
  atom.add_atom(std::numbers::pi, 2.0);  // mass scale does not matter (normalised)
  uniform.add_uniform(1.0);
  EXPECT_NEAR(kolmogorov_distance(atom, uniform, 256, 0.0), 0.5, 1e-12);
  // Smoothed: the step becomes a ramp of width w around π, the uniform's CDF barely bends.
  EXPECT_NEAR(kolmogorov_distance(atom, uniform), 0.5, 0.01);
  EXPECT_NEAR(kolmogorov_distance(atom, atom), 0.0, 1e-12);
  PhaseDistribution empty;
  EXPECT_EQ(kolmogorov_distance(atom, empty), -1);
}

TEST(Kolmogorov, TwoDiracsMovedApart) {
  // Atoms (1 rad, ½) and (2 rad, ½) vs (1.5 rad, ½), (2 rad, ½): on [1, 1.5) the CDFs differ by ½.
  PhaseDistribution a, b;
  a.add_atom(1.0, 0.5);
  a.add_atom(2.0, 0.5);
  b.add_atom(1.5, 0.5);
  b.add_atom(2.0, 0.5);
  EXPECT_NEAR(kolmogorov_distance(a, b), 0.5, 1e-12);
  // A shift of a quarter window costs a quarter of the atom's share (¼ · ½), not all of it.
  PhaseDistribution c, d;
  c.add_atom(1.0, 0.5);
  c.add_atom(2.0, 0.5);
  d.add_atom(1.0 + kCdfWindowRad / 4, 0.5);
  d.add_atom(2.0, 0.5);
  EXPECT_NEAR(kolmogorov_distance(c, d, 4096), 0.125, 0.01);
  EXPECT_NEAR(kolmogorov_distance(c, d, 4096, 0.0), 0.5, 1e-12);
}

TEST(Kolmogorov, WrappedBoxAndNarrowEmg) {
  // A box over two whole turns is uniform; a box [2π − 0.5, 2π + 0.5) wraps: half its mass lies in
  // [0, 0.5).
  PhaseDistribution box, uniform;
  box.add_box(0.3, 2 * kTwoPi, 1.0);
  uniform.add_uniform(1.0);
  EXPECT_NEAR(kolmogorov_distance(box, uniform), 0.0, 1e-9);
  PhaseDistribution wrap;
  wrap.add_box(kTwoPi - 0.5, 1.0, 1.0);
  EXPECT_NEAR(wrap.cumulative(0.5), 0.5, 1e-12);
  EXPECT_NEAR(wrap.cumulative(kTwoPi - 0.5), 0.5, 1e-12);
  // EMG: σ → 0, τ → 0 tends to the atom (on the grid: the atom at 2 rad lies inside a grid step);
  // a pure exponential has CDF 1 − e^{−x/τ}.
  PhaseDistribution emg, atom;
  emg.add_emg(2.0, 1e-4, 1e-4, 1.0);
  atom.add_atom(2.0, 1.0);
  EXPECT_LT(kolmogorov_distance(emg, atom), 0.01);
  PhaseDistribution exponential;
  exponential.add_emg(1.0, 0.0, 0.5, 1.0);
  // Mass in [0, 2] modulo 2π: the first turn's 1 − e^{−(2−1)/τ} plus the tail that wraps in from
  // [2π, 2π + 2] (and further turns, negligible).
  double expected = 1 - std::exp(-2.0);
  for (int k = 1; k <= 3; ++k)
    expected += std::exp(-(k * kTwoPi - 1) / 0.5) - std::exp(-(k * kTwoPi + 1) / 0.5);
  EXPECT_NEAR(exponential.cumulative(2.0), expected, 1e-12);
  // Gaussian ∗ exponential: mean μ + τ; its CDF at the mean of a symmetric-ish case is in (0, 1).
  PhaseDistribution g;
  g.add_emg(3.0, 0.2, 0.3, 1.0);
  EXPECT_NEAR(g.total(), 1.0, 1e-9);
  EXPECT_GT(g.cumulative(3.3), 0.4);
  EXPECT_LT(g.cumulative(3.3), 0.75);
}

}  // namespace
