// MESE density (seed 000, Theorem 1 / Eq. 2), dense frame evaluation and cumulative density.
#include "tofpipe/core/mese.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "mese_test_support.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using testing::Cd;
using testing::kTau;

/// Peaks of h (minima of D) located by dense sampling: break points for the quadrature.
std::vector<double> peak_breaks(const MeseModel<double>& model) {
  std::vector<double> breaks;
  const int n = 4096;
  std::vector<double> d(n);
  for (int i = 0; i < n; ++i) d[i] = mese_denominator(model, kTau * i / n);
  for (int i = 0; i < n; ++i) {
    const double l = d[(i + n - 1) % n], r = d[(i + 1) % n];
    if (d[i] <= l && d[i] <= r) {
      // Golden-section refine the minimum inside the bracket so the break sits on the peak.
      double a = kTau * (i - 1) / n, b = kTau * (i + 1) / n;
      for (int it = 0; it < 80; ++it) {
        const double x1 = b - 0.618033988749895 * (b - a), x2 = a + 0.618033988749895 * (b - a);
        if (mese_denominator(model, x1) < mese_denominator(model, x2))
          b = x2;
        else
          a = x1;
      }
      double p = 0.5 * (a + b);
      if (p < 0) p += kTau;
      if (p >= kTau) p -= kTau;
      breaks.push_back(p);
    }
  }
  for (int i = 1; i < 16; ++i) breaks.push_back(kTau * i / 16);
  return breaks;
}

/// ∫₀^{2π} h(φ) e^{ijφ} dφ by adaptive Gauss–Kronrod split at the peaks.
Cd quadrature_moment(const MeseModel<double>& model, int j, const std::vector<double>& breaks,
                     double tol) {
  const double re = testing::integrate(
      [&](double p) { return mese_density(model, p) * std::cos(j * p); }, 0, kTau, breaks, tol);
  const double im = testing::integrate(
      [&](double p) { return mese_density(model, p) * std::sin(j * p); }, 0, kTau, breaks, tol);
  return {re, im};
}

std::vector<Cd> test_moments(std::mt19937_64& rng, int m, int variant) {
  switch (variant % 4) {
    case 0: {  // sparse + 10 % uniform
      return testing::random_sparse(rng, 1 + static_cast<int>(rng() % m), 0.1).moments(m);
    }
    case 1: {  // nearly singular: m returns + 1e-6 uniform
      return testing::random_sparse(rng, m, 1e-6).moments(m);
    }
    case 2: {  // fewer returns than m, tiny uniform part: λ_min ≈ 1e-5 b0
      return testing::random_sparse(rng, std::max(1, m / 2), 1e-5).moments(m);
    }
    default: {  // smooth: two wrapped Gaussians
      std::uniform_real_distribution<double> u(0, kTau), s(0.1, 0.6);
      auto b = testing::gaussian_moments(m, 1.0, u(rng), s(rng));
      const auto c = testing::gaussian_moments(m, 0.5, u(rng), s(rng));
      for (int k = 0; k <= m; ++k) b[k] += c[k];
      return b;
    }
  }
}

// Theorem 1: the MESE density reproduces all moments b_0..b_m. Complex b_j with non-zero imaginary
// parts make this test fail for the conjugate convention (h(−φ)), which pins e^{−ikφ} in D.
TEST(MeseTest, DensityReproducesMomentsTheorem1) {
  std::mt19937_64 rng(20151102);
  double worst = 0;
  for (int m = 1; m <= 8; ++m) {
    for (int variant = 0; variant < 8; ++variant) {
      const auto b = test_moments(rng, m, variant);
      const auto model = mese_prepare<double>(b);
      ASSERT_EQ(model.status, PixelStatus::ok) << "m=" << m << " variant=" << variant;
      const auto breaks = peak_breaks(model);
      const double b0 = b[0].real();
      for (int j = 0; j <= m; ++j) {
        const Cd got = quadrature_moment(model, j, breaks, 1e-13 * b0);
        const double err = std::abs(got - b[j]) / b0;
        worst = std::max(worst, err);
        EXPECT_LE(err, 1e-9) << "m=" << m << " variant=" << variant << " j=" << j << " got " << got
                             << " want " << b[j];
      }
    }
  }
  std::printf("Theorem 1: worst |moment(h) - b_j| / b0 = %.3g\n", worst);
}

TEST(MeseTest, ConjugateConventionWouldFail) {
  // Guard against a test that cannot fail: h(2π − φ) has moments conj(b_j) ≠ b_j.
  std::mt19937_64 rng(7);
  const auto b = testing::random_sparse(rng, 2, 0.2).moments(3);
  const auto model = mese_prepare<double>(b);
  const auto breaks = peak_breaks(model);
  const double re = testing::integrate(
      [&](double p) { return mese_density(model, kTau - p) * std::cos(p); }, 0, kTau, {}, 1e-12);
  const double im = testing::integrate(
      [&](double p) { return mese_density(model, kTau - p) * std::sin(p); }, 0, kTau, {}, 1e-12);
  EXPECT_GT(std::abs(Cd(re, im) - b[1]), 1e-3);
  EXPECT_LT(std::abs(Cd(re, im) - std::conj(b[1])), 1e-6);
  (void)breaks;
}

TEST(MeseTest, TrigCoefficientsMatchComplexForm) {
  std::mt19937_64 rng(3);
  for (int m = 1; m <= 8; ++m) {
    const auto b = test_moments(rng, m, 0);
    const auto model = mese_prepare<double>(b);
    for (int i = 0; i < 50; ++i) {
      const double p = kTau * i / 50.0 + 0.01;
      double series = model.cos_coeff[0];
      for (int l = 1; l <= m; ++l)
        series += model.cos_coeff[l] * std::cos(l * p) + model.sin_coeff[l] * std::sin(l * p);
      EXPECT_NEAR(series, mese_denominator(model, p), 1e-10 * model.cos_coeff[0]);
    }
  }
}

TEST(MeseTest, InvalidInputGivesFlaggedBoundedFallback) {
  // Not positive definite (|b1| > b0): Prop. 1 says no density has these moments.
  const std::vector<Cd> bad = {Cd(1, 0), Cd(1.5, 0)};
  const auto model = mese_prepare<double>(bad);
  EXPECT_EQ(model.status, PixelStatus::invalid_measurement);
  EXPECT_NEAR(mese_density(model, 1.0), 1.0 / kTau, 1e-15);
  const std::vector<Cd> dark = {Cd(0, 0), Cd(0, 0)};
  EXPECT_EQ(mese_prepare<double>(dark).status, PixelStatus::no_signal);
  EXPECT_EQ(mese_density(mese_prepare<double>(dark), 0.5), 0.0);
  const std::vector<Cd> nan = {Cd(1, 0), Cd(std::nan(""), 0)};
  EXPECT_EQ(mese_prepare<double>(nan).status, PixelStatus::no_signal);
  const std::vector<Cd> too_long(kMaxOrder + 2, Cd(1, 0));
  EXPECT_EQ(mese_prepare<double>(too_long).status, PixelStatus::bad_parameter);
  const std::vector<Cd> too_short = {Cd(1, 0)};
  EXPECT_EQ(mese_prepare<double>(too_short).status, PixelStatus::bad_parameter);
}

TEST(MeseTest, UniformMomentsGiveUniformDensity) {
  const std::vector<Cd> b = {Cd(2.0, 0), Cd(0, 0), Cd(0, 0), Cd(0, 0)};
  const auto model = mese_prepare<double>(b);
  ASSERT_EQ(model.status, PixelStatus::ok);
  for (double p : {0.0, 1.0, 4.0}) EXPECT_NEAR(mese_density(model, p), 2.0 / kTau, 1e-15);
  const auto cum = mese_cumulative_prepare(b);
  EXPECT_NEAR(mese_cumulative(cum, kTau), 2.0, 1e-14);
  EXPECT_NEAR(mese_cumulative(cum, 1.0), 2.0 / kTau, 1e-14);
}

// ---- dense frame evaluation --------------------------------------------------------------------

TEST(MeseTest, FrameEvaluatorMatchesScalarDouble) {
  std::mt19937_64 rng(11);
  for (int n : {2, 3, 16, 17, 255, 256, 1000, 1001}) {
    const MeseFrameEvaluator<double> eval(n);
    for (int m = 1; m <= 8; ++m) {
      const auto b = test_moments(rng, m, static_cast<int>(rng() % 4));
      const auto model = mese_prepare<double>(b);
      std::vector<double> out(n);
      ASSERT_TRUE(eval.evaluate(model, out));
      for (int i = 0; i < n; ++i) {
        const double want = mese_density(model, eval.phase(i));
        // The cos/sin series loses accuracy where D is tiny (sharp peaks): ~eps · D(0-ish)/D.
        const double cond = model.cos_coeff[0] / mese_denominator(model, eval.phase(i));
        EXPECT_NEAR(out[i], want, std::abs(want) * 1e-13 * std::max(1.0, cond))
            << "n=" << n << " m=" << m << " i=" << i;
      }
    }
  }
}

TEST(MeseTest, FrameEvaluatorFloatAgreesWithDouble) {
  std::mt19937_64 rng(12);
  const int n = 1000;
  const MeseFrameEvaluator<float> evalf(n);
  double worst = 0;
  for (int m = 1; m <= 8; ++m) {
    for (int trial = 0; trial < 20; ++trial) {
      // Biased as the pipeline does (λ_min ≥ 4e-3 b0, Sec. 6): uniform fraction ≥ 1e-2.
      auto b = trial % 2 ? testing::random_sparse(rng, 1 + trial % m, 0.05).moments(m)
                         : test_moments(rng, m, 3);
      const double lambda_raw = min_eigen<double>(b).lambda;
      if (lambda_raw < 4e-3 * b[0].real()) b[0] += 4e-3 * b[0].real() - lambda_raw;
      std::vector<Complex<float>> bf(b.begin(), b.end());
      const auto md = mese_prepare<double>(b);
      const auto mf = mese_prepare<float>(bf);
      const double lambda_min = min_eigen<double>(b).lambda;
      ASSERT_EQ(mf.status, PixelStatus::ok);
      std::vector<float> out(n);
      ASSERT_TRUE(evalf.evaluate(mf, out));
      for (int i = 0; i < n; ++i) {
        const double want = mese_density(md, kTau * i / n);
        // Float error model: the cos/sin series rounds at ≈ ε_f · D(0-ish), so relative to h it
        // grows with cond = r₀ / D(φ); q itself carries ≈ cond(B) · ε_f = b₀/λ_min · ε_f.
        const double cond = md.cos_coeff[0] / mese_denominator(md, kTau * i / n);
        const double err = std::abs(out[i] - want) / want;
        const double allowed = 16 * 6e-8 * b[0].real() / lambda_min + 32 * 6e-8 * cond;
        worst = std::max(worst, err / allowed);
        EXPECT_LE(err, allowed) << "m=" << m << " trial=" << trial << " i=" << i;
      }
    }
  }
  std::printf("float frame vs double: worst error / allowed = %.3g\n", worst);
}

TEST(MeseTest, FrameBatchEqualsSingle) {
  std::mt19937_64 rng(13);
  const int n = 77;
  const MeseFrameEvaluator<float> eval(n);
  std::vector<MeseModel<float>> models;
  for (int p = 0; p < 9; ++p) {
    const auto b = test_moments(rng, 1 + p % 8, p);
    std::vector<Complex<float>> bf(b.begin(), b.end());
    models.push_back(mese_prepare<float>(bf));
  }
  std::vector<float> batch(models.size() * n), single(n);
  ASSERT_TRUE(eval.evaluate_batch(models, batch));
  for (std::size_t p = 0; p < models.size(); ++p) {
    ASSERT_TRUE(eval.evaluate(models[p], single));
    for (int i = 0; i < n; ++i) EXPECT_EQ(batch[p * n + i], single[i]);
  }
  std::vector<float> wrong(n + 1);
  EXPECT_FALSE(eval.evaluate(models[0], wrong));
  EXPECT_FALSE(eval.evaluate_batch(models, wrong));
  EXPECT_THROW(MeseFrameEvaluator<float>(1), std::invalid_argument);
}

TEST(MeseTest, FrameNeverProducesNanOrInf) {
  // A nearly singular B in float: D's series rounds to ≤ 0 near the peaks; the floor keeps h
  // finite.
  std::mt19937_64 rng(14);
  const MeseFrameEvaluator<float> eval(4096);
  std::vector<float> out(4096);
  for (int trial = 0; trial < 50; ++trial) {
    const int m = 1 + trial % 8;
    const auto b = testing::random_sparse(rng, m, 1e-7).moments(m);
    std::vector<Complex<float>> bf(b.begin(), b.end());
    const auto model = mese_prepare<float>(bf);
    ASSERT_TRUE(eval.evaluate(model, out));
    for (float v : out) {
      ASSERT_TRUE(std::isfinite(v));
      ASSERT_GE(v, 0.0f);
    }
  }
}

// ---- cumulative density ------------------------------------------------------------------------

TEST(MeseTest, CumulativeTotalMassIsB0EvenNearlySingular) {
  std::mt19937_64 rng(21);
  double worst = 0;
  for (int m = 1; m <= 8; ++m) {
    for (double fraction : {1e-1, 1e-4, 1e-8}) {
      for (int trial = 0; trial < 10; ++trial) {
        const auto r = testing::random_sparse(rng, 1 + trial % m, fraction);
        const auto b = r.moments(m);
        const auto model = mese_prepare<double>(b);
        ASSERT_EQ(model.status, PixelStatus::ok);
        const auto cum = mese_cumulative_prepare(b);
        ASSERT_EQ(cum.status, PixelStatus::ok) << "m=" << m << " fraction=" << fraction;
        const double err = std::abs(mese_total_mass(cum) - b[0].real()) / b[0].real();
        const double err2 = std::abs(mese_cumulative(cum, kTau) - b[0].real()) / b[0].real();
        worst = std::max({worst, err, err2});
        EXPECT_LE(err, 1e-9) << "m=" << m << " fraction=" << fraction << " trial=" << trial;
        EXPECT_LE(err2, 1e-9) << "m=" << m << " fraction=" << fraction << " trial=" << trial;
      }
    }
  }
  std::printf("H(2pi) vs b0: worst relative error = %.3g\n", worst);
}

TEST(MeseTest, CumulativeIsMonotoneAndMatchesQuadrature) {
  std::mt19937_64 rng(22);
  double worst = 0;
  for (int m = 1; m <= 8; ++m) {
    for (int variant = 0; variant < 4; ++variant) {
      const auto b = test_moments(rng, m, variant);
      const auto model = mese_prepare<double>(b);
      const auto cum = mese_cumulative_prepare(b);
      ASSERT_EQ(cum.status, PixelStatus::ok);
      const double b0 = b[0].real();
      double previous = 0;
      for (int i = 0; i <= 20000; ++i) {
        const double h = mese_cumulative(cum, kTau * i / 20000);
        EXPECT_GE(h, previous - 1e-12 * b0) << "m=" << m << " variant=" << variant << " i=" << i;
        previous = h;
      }
      const auto breaks = peak_breaks(model);
      for (double p : {0.3, 1.7, 3.0, 4.4, 6.0}) {
        std::vector<double> inside;
        for (double x : breaks)
          if (x < p) inside.push_back(x);
        const double want = testing::integrate([&](double x) { return mese_density(model, x); }, 0,
                                               p, inside, 1e-13 * b0);
        const double err = std::abs(mese_cumulative(cum, p) - want) / b0;
        worst = std::max(worst, err);
        EXPECT_LE(err, 1e-9) << "m=" << m << " variant=" << variant << " phi=" << p;
      }
    }
  }
  std::printf("H(phi) vs adaptive quadrature: worst error / b0 = %.3g\n", worst);
}

// Stress cases for the partial fractions: returns closer than the resolution (one merged peak),
// wide smooth densities and a nearly uniform one (poles clustered near 0).
TEST(MeseTest, CumulativeRobustForMergedSmoothAndNearlyUniform) {
  std::vector<std::vector<Cd>> cases;
  for (double sep : {1e-2, 1e-4})
    for (int m : {2, 8})
      cases.push_back(testing::SparseResponse{{2.0, 2.0 + sep}, {1.0, 0.7}, 1e-5}.moments(m));
  for (double sigma : {0.5, 2.0, 3.0})
    cases.push_back(testing::gaussian_moments(8, 1.0, 2.0, sigma));
  cases.push_back({Cd(1, 0), Cd(1e-9, 0), Cd(0, 1e-12), Cd(0, 0), Cd(1e-14, 0)});
  double worst = 0;
  for (const auto& b : cases) {
    const auto cum = mese_cumulative_prepare(b);
    ASSERT_EQ(cum.status, PixelStatus::ok);
    const auto model = mese_prepare<double>(b);
    const double b0 = b[0].real();
    EXPECT_NEAR(mese_total_mass(cum), b0, 1e-12 * b0);
    for (double p : {0.5, 1.5, 2.003, 4.0, 6.0}) {
      const double want = testing::integrate([&](double x) { return mese_density(model, x); }, 0, p,
                                             {2.0, 2.0001, 2.01}, 1e-13 * b0);
      const double err = std::abs(mese_cumulative(cum, p) - want) / b0;
      worst = std::max(worst, err);
      EXPECT_LE(err, 1e-9) << "m=" << b.size() - 1 << " phi=" << p;
    }
  }
  std::printf("cumulative stress cases: worst error / b0 = %.3g\n", worst);
}

TEST(MeseTest, CumulativeFrameSumsToB0) {
  std::mt19937_64 rng(23);
  const auto b = testing::random_sparse(rng, 3, 1e-3).moments(5);
  const auto cum = mese_cumulative_prepare(b);
  std::vector<double> mass(1000);
  ASSERT_TRUE(mese_cumulative_frame(cum, mass));
  double total = 0;
  for (double v : mass) {
    EXPECT_GE(v, 0.0);
    total += v;
  }
  EXPECT_NEAR(total, b[0].real(), 1e-12 * b[0].real());
  std::vector<double> empty;
  EXPECT_FALSE(mese_cumulative_frame(cum, empty));
  // Whole turns add b0.
  EXPECT_NEAR(mese_cumulative(cum, kTau + 1.0), b[0].real() + mese_cumulative(cum, 1.0), 1e-12);
}

// ---- known answers -----------------------------------------------------------------------------

TEST(MeseTest, KnownAnswerVectors) {
  std::string about, error;
  const auto records =
      testing::read_vectors(std::string(TOFPIPE_VECTORS_DIR) + "/moments.jsonl", about, error);
  ASSERT_FALSE(records.empty()) << error;
  // The file must state the convention this code implements.
  ASSERT_NE(about.find("exp(+i j phi)"), std::string::npos) << about;
  ASSERT_NE(about.find("1/(2 pi)"), std::string::npos) << about;
  int checked = 0;
  double worst = 0, worst_well_conditioned = 0;
  for (const auto& r : records) {
    if (r.mese_phi.empty()) continue;
    ASSERT_EQ(r.mese_phi.size(), r.mese_density.size());
    ASSERT_EQ(static_cast<int>(r.b.size()), r.m + 1);
    const auto model = mese_prepare<double>(r.b);
    ASSERT_EQ(model.status, PixelStatus::ok) << r.kind << " m=" << r.m;
    // Both the file's generator and this code solve Bq = e₀ in double: each carries a relative
    // error ≈ ε·b₀/λ_min (an exact rational solve of the file's b shows the file itself is off by
    // 3.7e-8 for its worst record, λ_min/b₀ = 2e-9). Hence the condition-aware tolerance.
    const double cond = r.b[0].real() / r.lambda_min;
    const double allowed = 1e-11 + 64 * 2.2e-16 * cond;
    for (std::size_t i = 0; i < r.mese_phi.size(); ++i) {
      const double got = mese_density(model, r.mese_phi[i]);
      const double err = std::abs(got - r.mese_density[i]) / r.mese_density[i];
      worst = std::max(worst, err);
      if (cond < 1e4) worst_well_conditioned = std::max(worst_well_conditioned, err);
      EXPECT_LE(err, allowed) << r.kind << " m=" << r.m << " phi=" << r.mese_phi[i]
                              << " b0/lambda_min=" << cond;
    }
    ++checked;
  }
  EXPECT_GT(checked, 50);
  std::printf(
      "moments.jsonl: %d records with MESE samples, worst relative error %.3g (%.3g where "
      "b0/lambda_min < 1e4)\n",
      checked, worst, worst_well_conditioned);
}

// mese_prepare_batch (16 pixels per SIMD pass) must give each pixel the model of the per-pixel
// mese_prepare<float>: same status, same q and trig coefficients to float rounding. Pixel counts
// that are not multiples of 16 exercise the padded tail; invalid (|b₁| > b₀), dark (b₀ = 0) and
// non-finite pixels are mixed in.
TEST(MeseTest, PrepareBatchEqualsPerPixelFloat) {
  std::mt19937_64 rng(77);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int m = 1; m <= 8; ++m) {
    const int pixels = 1000 + m;
    std::array<std::vector<float>, kMaxSize> re, im;
    for (int j = 0; j <= m; ++j) {
      re[j].resize(pixels);
      im[j].resize(pixels);
    }
    for (int p = 0; p < pixels; ++p) {
      auto b =
          testing::random_sparse(rng, 1 + static_cast<int>(rng() % m), 0.3 * unit(rng)).moments(m);
      for (int j = 1; j <= m; ++j) b[j] += Cd(1e-3 * noise(rng), 1e-3 * noise(rng));
      bias<double>(b, 4e-3);
      if (p % 17 == 3) b[1] = 1.5 * b[0];  // not positive definite
      if (p % 29 == 5) b[0] = 0;           // no signal
      if (p % 31 == 7) b[m] = Cd(std::numeric_limits<double>::quiet_NaN(), 0);
      for (int j = 0; j <= m; ++j) {
        re[j][p] = static_cast<float>(b[j].real());
        im[j][p] = static_cast<float>(b[j].imag());
      }
    }
    std::array<std::span<const float>, kMaxSize> rs{}, is{};
    for (int j = 0; j <= m; ++j) {
      rs[j] = re[j];
      is[j] = im[j];
    }
    std::vector<MeseModel<float>> models(pixels);
    ASSERT_TRUE(mese_prepare_batch(m, rs, is, models));
    double worst = 0;
    int ok = 0;
    for (int p = 0; p < pixels; ++p) {
      std::vector<Complex<float>> b(m + 1);
      for (int j = 0; j <= m; ++j) b[j] = {re[j][p], im[j][p]};
      const auto single = mese_prepare<float>(b);
      ASSERT_EQ(models[p].status, single.status) << "m=" << m << " p=" << p;
      ASSERT_EQ(models[p].m, single.m);
      EXPECT_FLOAT_EQ(models[p].total_mass, single.total_mass);
      EXPECT_FLOAT_EQ(models[p].scale, single.scale);
      if (single.status != PixelStatus::ok) continue;
      ++ok;
      double size = 0, p_size = 0;
      for (int k = 0; k <= m; ++k) size = std::max(size, double(std::abs(single.q[k])));
      for (int k = 0; k <= m; ++k) p_size = std::max(p_size, double(std::abs(single.p[k])));
      for (int k = 0; k <= m; ++k) {
        worst = std::max(worst, double(std::abs(models[p].q[k] - single.q[k])) / size);
        worst = std::max(worst, double(std::abs(models[p].p[k] - single.p[k])) / p_size);
        worst = std::max(worst, std::abs(double(models[p].cos_coeff[k] - single.cos_coeff[k])) /
                                    single.cos_coeff[0]);
        worst = std::max(worst, std::abs(double(models[p].sin_coeff[k] - single.sin_coeff[k])) /
                                    single.cos_coeff[0]);
      }
    }
    EXPECT_GT(ok, pixels / 2);
    EXPECT_LT(worst, 1e-5) << "m=" << m;  // float rounding (λ_min ≥ 4e-3 b₀ after biasing)
    // With the shifted test (the one BatchSolver runs before bias()): same models, and the flag
    // equals levinson_shifted<float>(b, ε b₀).positive_definite. ε = 2e-2 lies inside the λ_min/b₀
    // range of these pixels, so both outcomes occur; a pixel at the boundary may differ by
    // rounding.
    const float epsilon = 2e-2f;
    std::vector<std::uint8_t> shifted(pixels);
    std::vector<MeseModel<float>> again(pixels);
    ASSERT_TRUE(mese_prepare_batch(m, rs, is, epsilon, shifted, again));
    int differ = 0, positive = 0;
    for (int p = 0; p < pixels; ++p) {
      std::vector<Complex<float>> b(m + 1);
      for (int j = 0; j <= m; ++j) b[j] = {re[j][p], im[j][p]};
      const bool expected = levinson_shifted<float>(b, epsilon * re[0][p]).positive_definite;
      differ += (shifted[p] != 0) != expected;
      positive += expected;
      ASSERT_EQ(again[p].status, models[p].status);
      EXPECT_EQ(again[p].q[m], models[p].q[m]);
    }
    EXPECT_GT(positive, pixels / 10) << "m=" << m;
    EXPECT_LT(positive, pixels * 9 / 10) << "m=" << m;
    EXPECT_LE(differ, pixels / 200) << "m=" << m;
    std::printf("m=%d: shifted PD test %d of %d positive, %d differ from levinson_shifted\n", m,
                positive, pixels, differ);
  }
  // Shape errors write nothing.
  std::array<std::span<const float>, kMaxSize> empty{};
  std::vector<MeseModel<float>> models(3);
  EXPECT_FALSE(mese_prepare_batch(4, empty, empty, models));
  EXPECT_FALSE(mese_prepare_batch(0, empty, empty, models));
}

}  // namespace
}  // namespace tofpipe::core
