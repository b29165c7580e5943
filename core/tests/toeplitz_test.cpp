// Levinson–Durbin, Proposition 1, smallest eigenpair, biasing and b0 estimation against dense
// brute-force references (toeplitz_reference.hpp). Seed 000: Prop. 1 (Sec. 3.3), Sec. 4.3, 5.1.
#include "tofpipe/core/toeplitz.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "toeplitz_reference.hpp"

namespace tofpipe::core {
namespace {

using testing::cd;

std::vector<cd> random_harmonics(std::mt19937& rng, int m, double b0) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<cd> b(m + 1);
  b[0] = b0;
  for (int j = 1; j <= m; ++j) b[j] = cd(g(rng), g(rng));
  return b;
}

std::vector<cd> random_sparse(std::mt19937& rng, int m, int returns, double uniform) {
  std::uniform_real_distribution<double> phase(0.0, kTwoPi), weight(0.2, 1.0);
  std::vector<double> p(returns), w(returns);
  for (int k = 0; k < returns; ++k) {
    p[k] = phase(rng);
    w[k] = weight(rng);
  }
  return testing::sparse_moments(m, p, w, uniform);
}

std::vector<std::complex<float>> to_float(const std::vector<cd>& b) {
  std::vector<std::complex<float>> f(b.size());
  for (std::size_t i = 0; i < b.size(); ++i) f[i] = std::complex<float>(b[i]);
  return f;
}

/// Garbage moments: random magnitudes over 1e-30..1e30 (float-safe 1e-18..1e18), random signs
/// of b0, exact zeros, a few huge harmonics — the inputs a broken sensor can produce.
TEST(Levinson, PredictorAndQSolveTheDenseSystem) {
  std::mt19937 rng(1);
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int trial = 0; trial < 20; ++trial) {
      const auto b = random_sparse(rng, m, 1 + trial % m, 0.05 + 0.1 * (trial % 3));
      const auto lev = levinson<double>(b);
      ASSERT_TRUE(lev.positive_definite) << "m=" << m;
      EXPECT_EQ(lev.failed_at, -1);
      const auto dense = testing::dense_toeplitz(b);
      std::vector<cd> e0(m + 1);
      e0[0] = 1;
      const auto q_ref = testing::dense_solve(dense, e0);
      double qnorm = 0, err = 0;
      for (int j = 0; j <= m; ++j) {
        qnorm = std::max(qnorm, std::abs(q_ref[j]));
        err = std::max(err, std::abs(q_ref[j] - lev.q[j]));
      }
      EXPECT_LT(err, 1e-9 * qnorm) << "m=" << m << " trial=" << trial;
      // B a = E_m e0 and the E_k recursion E_k = E_{k-1}(1 − |κ_k|²).
      EXPECT_EQ(lev.predictor[0], cd(1));
      for (int j = 0; j <= m; ++j) {
        cd s = 0;
        for (int k = 0; k <= m; ++k) s += dense[j][k] * lev.predictor[k];
        EXPECT_NEAR(std::abs(s - (j == 0 ? cd(lev.prediction_error[m]) : cd(0))), 0,
                    1e-10 * b[0].real());
      }
      for (int k = 1; k <= m; ++k) {
        EXPECT_NEAR(lev.prediction_error[k],
                    lev.prediction_error[k - 1] * (1 - std::norm(lev.reflection[k - 1])),
                    1e-12 * b[0].real());
      }
      // Float hot path agrees with the double reference.
      const auto bf = to_float(b);
      const auto levf = levinson<float>(bf);
      if (levf.positive_definite && lev.prediction_error[m] > 1e-2 * b[0].real()) {
        for (int j = 0; j <= m; ++j) EXPECT_LT(std::abs(cd(levf.q[j]) - q_ref[j]), 1e-3 * qnorm);
      }
    }
  }
}

// Prop. 1 (seed 000, Sec. 3.3): B PD ⇔ b0 > 0 and all |κ_k| < 1.
TEST(Levinson, Proposition1MatchesDenseSpectrum) {
  std::mt19937 rng(2);
  int pd = 0, not_pd = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int trial = 0; trial < 60; ++trial) {
      const double b0 = 0.5 + 0.25 * trial;  // from clearly indefinite to clearly PD
      const auto b = random_harmonics(rng, m, b0);
      const double lmin = testing::hermitian_eigen(testing::dense_toeplitz(b)).values[0];
      if (std::abs(lmin) < 1e-9 * b0) continue;
      const auto lev = levinson<double>(b);
      EXPECT_EQ(lev.positive_definite, lmin > 0) << "m=" << m << " λmin=" << lmin;
      EXPECT_EQ(is_positive_definite<double>(b), lmin > 0);
      if (lmin > 0) {
        ++pd;
        for (int k = 0; k < m; ++k) EXPECT_LT(std::abs(lev.reflection[k]), 1.0);
      } else {
        ++not_pd;
        ASSERT_GE(lev.failed_at, 0);
        if (lev.failed_at > 0) {
          EXPECT_GE(std::abs(lev.reflection[lev.failed_at - 1]), 1.0);
        }
      }
    }
  }
  EXPECT_GT(pd, 50);
  EXPECT_GT(not_pd, 50);
  const std::vector<cd> negative_b0{cd(-1), cd(0.1)};
  EXPECT_FALSE(is_positive_definite<double>(negative_b0));
  EXPECT_EQ(levinson<double>(negative_b0).failed_at, 0);
}

struct EigenCase {
  std::vector<cd> b;
  int expected_multiplicity;  // 0: don't check
};

std::vector<EigenCase> eigen_cases(int m, std::mt19937& rng) {
  std::vector<EigenCase> cases;
  for (int t = 0; t < 6; ++t)
    cases.push_back({random_harmonics(rng, m, 0.5 + t), 0});  // indefinite/PD
  for (int t = 0; t < 4; ++t)
    cases.push_back({random_sparse(rng, m, m, 0.1 * t), 0});  // PD / singular
  cases.push_back({random_sparse(rng, m, m, 1e-9), 0});       // nearly singular
  for (int k = 1; k < m; ++k)
    cases.push_back({random_sparse(rng, m, k, 0.0), m + 1 - k});  // repeated 0
  for (int k = 1; k < m; ++k)
    cases.push_back({random_sparse(rng, m, k, 0.3), m + 1 - k});  // repeated 0.3
  return cases;
}

TEST(MinEigen, MatchesJacobiInDouble) {
  std::mt19937 rng(3);
  double worst_lambda = 0, worst_residual = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (const auto& c : eigen_cases(m, rng)) {
      const auto dense = testing::dense_toeplitz(c.b);
      const auto ref = testing::hermitian_eigen(dense);
      const auto me = min_eigen<double>(c.b);
      ASSERT_TRUE(me.converged) << "m=" << m;
      ASSERT_TRUE(std::isfinite(me.lambda));
      const double scale = me.scale;
      EXPECT_NEAR(me.lambda, ref.values[0], 1e-12 * scale) << "m=" << m;
      EXPECT_LE(me.lower, ref.values[0] + 1e-13 * scale);
      EXPECT_GE(me.upper, ref.values[0] - 1e-13 * scale);
      const double residual =
          testing::eigen_residual(dense, me.lambda, std::span(me.vector.data(), m + 1));
      EXPECT_LT(residual, 1e-9 * scale) << "m=" << m;
      double norm = 0;
      for (int j = 0; j <= m; ++j) norm += std::norm(me.vector[j]);
      EXPECT_NEAR(norm, 1.0, 1e-12);
      if (c.expected_multiplicity > 0) {
        EXPECT_EQ(me.multiplicity_hint, c.expected_multiplicity) << "m=" << m;
        EXPECT_EQ(me.order, m + 1 - c.expected_multiplicity);
        EXPECT_NEAR(ref.values[c.expected_multiplicity - 1], ref.values[0], 1e-10 * scale);
      }
      EXPECT_LE(me.iterations, 100);
      worst_lambda = std::max(worst_lambda, std::abs(me.lambda - ref.values[0]) / scale);
      worst_residual = std::max(worst_residual, residual / scale);
    }
  }
  RecordProperty("worst_relative_lambda_error", std::to_string(worst_lambda));
  RecordProperty("worst_relative_residual", std::to_string(worst_residual));
  std::printf("double: max |Δλ|/scale = %.3g, max residual/scale = %.3g\n", worst_lambda,
              worst_residual);
}

TEST(MinEigen, MatchesJacobiInFloat) {
  std::mt19937 rng(4);
  double worst_lambda = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (const auto& c : eigen_cases(m, rng)) {
      const auto dense = testing::dense_toeplitz(c.b);
      const auto ref = testing::hermitian_eigen(dense);
      const auto bf = to_float(c.b);
      const auto me = min_eigen<float>(bf);
      ASSERT_TRUE(me.converged) << "m=" << m;
      const double scale = me.scale;
      EXPECT_NEAR(me.lambda, ref.values[0], 2e-5 * scale) << "m=" << m;
      std::vector<cd> v(m + 1);
      for (int j = 0; j <= m; ++j) v[j] = cd(me.vector[j]);
      EXPECT_LT(testing::eigen_residual(dense, me.lambda, v), 2e-3 * scale) << "m=" << m;
      if (c.expected_multiplicity > 0) {
        // In float, random returns closer than the float resolution merge (order drops further).
        EXPECT_GE(me.multiplicity_hint, c.expected_multiplicity);
      }
      worst_lambda = std::max(worst_lambda, std::abs(me.lambda - ref.values[0]) / scale);
    }
  }
  std::printf("float: max |Δλ|/scale = %.3g\n", worst_lambda);
}

TEST(MinEigen, DegenerateInputsStayBounded) {
  const std::vector<cd> zero(5, cd(0));
  const auto me = min_eigen<double>(zero);
  EXPECT_TRUE(me.converged);
  EXPECT_EQ(me.lambda, 0.0);
  EXPECT_EQ(me.multiplicity_hint, 5);
  const std::vector<cd> nan{cd(std::nan(""), 0), cd(0.5)};
  const auto bad = min_eigen<double>(nan);
  EXPECT_FALSE(bad.converged);
  EXPECT_TRUE(std::isfinite(bad.lambda));
  const std::vector<cd> too_long(kMaxSize + 1, cd(1));
  EXPECT_FALSE(min_eigen<double>(too_long).converged);
  const std::vector<cd> diagonal{cd(2.5), cd(0), cd(0)};
  EXPECT_NEAR(min_eigen<double>(diagonal).lambda, 2.5, 1e-14);
  EXPECT_EQ(min_eigen<double>(diagonal).multiplicity_hint, 3);
}

// Sec. 4.3: λ_min(B) = b0 + λ_min(A₀) and λ_min(s·A₀) = s·λ_min(A₀) for s ≥ 0.
TEST(Bias, ZeroDiagonalIdentities) {
  std::mt19937 rng(5);
  for (int m = 1; m <= kMaxOrder; ++m) {
    auto b = random_harmonics(rng, m, 3.0);
    const double l0 = min_eigen_zero_diagonal<double>(b);
    EXPECT_LT(l0, 0.0);
    EXPECT_NEAR(min_eigen<double>(b).lambda, 3.0 + l0, 1e-12 * min_eigen<double>(b).scale);
    auto half = b;
    for (int j = 1; j <= m; ++j) half[j] *= 0.5;
    EXPECT_NEAR(min_eigen_zero_diagonal<double>(half), 0.5 * l0, 1e-12 * std::abs(l0) * m);
  }
}

TEST(Bias, BothModesReachEpsilonExactly) {
  std::mt19937 rng(6);
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int trial = 0; trial < 10; ++trial) {
      // Sparse response plus noise: B indefinite or nearly singular.
      auto b = random_sparse(rng, m, 1 + trial % m, 0.0);
      std::normal_distribution<double> g(0, 0.02);
      for (int j = 1; j <= m; ++j) b[j] += cd(g(rng), g(rng));
      const double b0 = b[0].real();
      const double eps_rel = kDefaultRelativeBias;
      for (const BiasMode mode : {BiasMode::raise_b0, BiasMode::scale_harmonics}) {
        auto biased = b;
        const auto res = bias<double>(biased, eps_rel, mode);
        const double after = min_eigen<double>(biased).lambda;
        const double before = min_eigen<double>(b).lambda;
        EXPECT_NEAR(res.lambda_min_before, before, 1e-12 * b0 * (2 * m + 1));
        if (before < eps_rel * b0) {
          EXPECT_TRUE(res.changed);
          EXPECT_NEAR(after, eps_rel * b0, 1e-12 * b0 * (2 * m + 1)) << "m=" << m;
          EXPECT_NEAR(res.lambda_min_after, after, 1e-12 * b0 * (2 * m + 1));
          if (mode == BiasMode::scale_harmonics) {
            EXPECT_EQ(biased[0], b[0]);  // brightness kept
            EXPECT_GT(res.scale, 0.0);
            EXPECT_LT(res.scale, 1.0);
            for (int j = 1; j <= m; ++j)
              EXPECT_NEAR(std::abs(biased[j] - res.scale * b[j]), 0, 1e-15);
          } else {
            for (int j = 1; j <= m; ++j) EXPECT_EQ(biased[j], b[j]);  // harmonics kept
          }
        } else {
          EXPECT_FALSE(res.changed);
          EXPECT_EQ(biased, b);
        }
      }
    }
  }
}

TEST(Bias, FloatHotPath) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 0.02);
  int changed = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int trial = 0; trial < 5; ++trial) {
      auto bd = random_sparse(rng, m, 1 + trial % m, 0.0);
      for (int j = 1; j <= m; ++j) bd[j] += cd(g(rng), g(rng));
      auto b = to_float(bd);
      const float b0 = b[0].real();
      const float before = min_eigen<float>(b).lambda;
      const auto res = bias<float>(b, 4e-3f, BiasMode::raise_b0);
      EXPECT_EQ(res.changed, before < 4e-3f * b0);
      if (res.changed) {
        ++changed;
        EXPECT_NEAR(min_eigen<float>(b).lambda, 4e-3f * b0, 3e-6f * min_eigen<float>(b).scale);
      }
    }
  }
  EXPECT_GT(changed, 20);
}

TEST(EstimateB0, UniformPartIsEpsilonTimesHarmonicScale) {
  std::mt19937 rng(8);
  for (int m = 1; m <= kMaxOrder; ++m) {
    auto b = random_sparse(rng, m, std::max(1, m / 2), 0.7);
    b[0] = 0;  // not measured
    const double l0 = min_eigen_zero_diagonal<double>(b);
    const double b0 = estimate_b0<double>(b, 1e-2);
    EXPECT_EQ(b[0].real(), b0);
    EXPECT_NEAR(b0, -1.01 * l0, 1e-14 * std::abs(l0));
    EXPECT_NEAR(min_eigen<double>(b).lambda, -1e-2 * l0, 1e-12 * min_eigen<double>(b).scale);
  }
}

TEST(Fuzz, EigenAndBiasNeverProduceNaN) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 3000; ++trial) {
    const int m = 1 + trial % kMaxOrder;
    auto bf = testing::garbage<float>(rng, m);
    auto bd = testing::garbage<double>(rng, m);
    const auto ef = min_eigen<float>(bf);
    const auto ed = min_eigen<double>(bd);
    ASSERT_TRUE(std::isfinite(ef.lambda) && std::isfinite(ed.lambda)) << trial;
    ASSERT_LE(ef.iterations, 101);
    for (int j = 0; j <= m; ++j) {
      ASSERT_TRUE(std::isfinite(ef.vector[j].real()) && std::isfinite(ef.vector[j].imag()));
      ASSERT_TRUE(std::isfinite(ed.vector[j].real()) && std::isfinite(ed.vector[j].imag()));
    }
    EXPECT_TRUE(ef.converged) << trial;
    EXPECT_TRUE(ed.converged) << trial;
    auto biased = bf;
    const auto res =
        bias<float>(biased, 4e-3f, trial % 2 ? BiasMode::raise_b0 : BiasMode::scale_harmonics);
    ASSERT_TRUE(std::isfinite(res.lambda_min_after));
    for (const auto& x : biased) ASSERT_TRUE(std::isfinite(x.real()) && std::isfinite(x.imag()));
    ASSERT_TRUE(std::isfinite(estimate_b0<double>(bd)));
  }
}

}  // namespace
}  // namespace tofpipe::core
