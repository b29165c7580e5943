// Known answers: every vector of /work/shared/vectors/moments.jsonl (conventions on its first
// line) — validity (Prop. 1), λ_min(B), bias_b0 = ε − λ_min(A₀) with ε = 10⁻²·b0 (Sec. 4.3),
// Pisarenko returns and uniform λ (Thm. 2, Eq. 4, Sec. 5.1). MESE densities belong to mese_test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "vectors.hpp"

namespace tofpipe::core {
namespace {

using testing::JsonValue;

const std::vector<JsonValue>& vectors() {
  static const std::vector<JsonValue> v = [] {
    std::string error;
    auto lines = testing::read_json_lines(TOFPIPE_VECTORS_DIR "/moments.jsonl", error);
    if (!error.empty()) ADD_FAILURE() << error;
    return lines;
  }();
  return v;
}

double circular_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), kTwoPi);
  return std::min(d, kTwoPi - d);
}

double min_separation(const std::vector<double>& p) {
  double s = kTwoPi;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t k = i + 1; k < p.size(); ++k) s = std::min(s, circular_distance(p[i], p[k]));
  return s;
}

struct Worst {
  double lambda = 0, bias = 0, phase = 0, weight = 0, uniform = 0;
  void print(const char* what) const {
    std::printf(
        "%s: max |Δλ_min|/scale %.3g, |Δbias_b0|/b0 %.3g, |Δφ| %.3g rad, |Δw|/w %.3g, "
        "|Δλ_uniform|/scale %.3g\n",
        what, lambda, bias, phase, weight, uniform);
  }
};

TEST(KnownAnswers, FileStatesOurConventions) {
  ASSERT_GE(vectors().size(), 385u);
  const std::string about = vectors()[0].at("about").string;
  EXPECT_NE(about.find("b_j = integral h(phi) exp(+i j phi) dphi"), std::string::npos) << about;
  EXPECT_NE(about.find("B_jk = b_(j-k)"), std::string::npos);
  EXPECT_NE(about.find("uniform_lambda = 2 pi * uniform density"), std::string::npos);
}

TEST(KnownAnswers, DoubleReferencePath) {
  Worst worst, worst_clustered;
  int checked = 0, sparse_checked = 0, clustered_count = 0;
  for (std::size_t i = 1; i < vectors().size(); ++i) {
    const JsonValue& v = vectors()[i];
    const std::string kind = v.at("kind").string;
    const int m = static_cast<int>(v.at("m").number);
    const auto b = v.at("b").complexes();
    ASSERT_EQ(static_cast<int>(b.size()), m + 1) << "line " << i + 1;
    const double b0 = b[0].real();
    const std::string where =
        "line " + std::to_string(i + 1) + " (" + kind + ", m=" + std::to_string(m) + ")";

    const auto eig = min_eigen<double>(b);
    ASSERT_TRUE(eig.converged) << where;
    const double lambda = v.at("lambda_min").number;
    EXPECT_NEAR(eig.lambda, lambda, 1e-13 * eig.scale) << where;
    worst.lambda = std::max(worst.lambda, std::abs(eig.lambda - lambda) / eig.scale);

    // Validity = PSD within tolerance; Prop. 1 (Levinson) for the clearly (in)definite ones.
    EXPECT_EQ(eig.lambda >= -1e-9 * b0, v.at("valid").boolean) << where;
    if (lambda > 1e-9 * b0) {
      EXPECT_TRUE(is_positive_definite<double>(b)) << where;
      EXPECT_TRUE(v.at("positive_definite").boolean) << where;
    } else if (lambda < -1e-9 * b0) {
      EXPECT_FALSE(is_positive_definite<double>(b)) << where;
      EXPECT_FALSE(v.at("positive_definite").boolean) << where;
    }  // else: singular to rounding (exactly sparse, λ ~ 1e-10..1e-17): PD is a tolerance call

    // Biasing with ε = 10⁻²·b0 (Sec. 4.3): bias_b0 = ε − λ_min(A₀).
    const double bias_b0 = v.at("bias_b0_for_eps_1e-2_b0").number;
    const double l0 = min_eigen_zero_diagonal<double>(b);
    EXPECT_NEAR(1e-2 * b0 - l0, bias_b0, 1e-13 * eig.scale) << where;
    worst.bias = std::max(worst.bias, std::abs(1e-2 * b0 - l0 - bias_b0) / b0);
    auto biased = b;
    const auto res = bias<double>(biased, 1e-2, BiasMode::raise_b0);
    EXPECT_EQ(res.changed, eig.lambda < 1e-2 * b0) << where;
    if (res.changed) {
      EXPECT_NEAR(biased[0].real(), bias_b0, 1e-13 * eig.scale) << where;
    }

    if (v.has("returns_phase")) {
      const auto phase = v.at("returns_phase").numbers();
      const auto weight = v.at("returns_weight").numbers();
      const auto r = pisarenko<double>(b);
      ASSERT_EQ(r.count, static_cast<int>(phase.size())) << where << " " << to_string(r.status);
      EXPECT_EQ(r.status, PixelStatus::ok) << where << " " << to_string(r.status);
      // Our decomposition explains the moments to rounding (Eq. 4 residual) …
      EXPECT_LT(r.residual, 1e-14) << where;
      // … and matches the generator's returns: to 1e-9 when they are well separated. Clusters
      // (returns < 0.1 rad apart, down to 0.008 rad at m = 8) are ill-conditioned: two answers
      // that both meet Eq. 4 to 1e-16 differ by up to ~3e-9 rad and ~1e-6 in weight, so there
      // the bounds are 1e-8 rad and 2e-6 relative.
      const bool clustered = min_separation(phase) < 0.1;
      const double phase_tol = clustered ? 1e-8 : 1e-9;
      const double weight_tol = clustered ? 2e-6 : 1e-9;
      Worst& w = clustered ? worst_clustered : worst;
      for (std::size_t k = 0; k < phase.size(); ++k) {
        // The vectors list returns sorted by phase in [0, 2π), like pisarenko().
        EXPECT_LT(circular_distance(r.phase[k], phase[k]), phase_tol) << where << " return " << k;
        EXPECT_NEAR(r.weight[k], weight[k], weight_tol * weight[k]) << where << " return " << k;
        w.phase = std::max(w.phase, circular_distance(r.phase[k], phase[k]));
        w.weight = std::max(w.weight, std::abs(r.weight[k] - weight[k]) / weight[k]);
      }
      clustered_count += clustered;
      if (v.has("uniform_lambda")) {
        const double u = v.at("uniform_lambda").number;
        EXPECT_NEAR(r.uniform_lambda, u, 1e-13 * eig.scale) << where;
        EXPECT_NEAR(r.uniform_density, v.at("uniform_density").number, 1e-13 * eig.scale) << where;
        worst.uniform = std::max(worst.uniform, std::abs(r.uniform_lambda - u) / eig.scale);
      }
      ++sparse_checked;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 384);
  EXPECT_EQ(sparse_checked, 192);
  worst.print("double");
  std::printf("double, %d clustered sparse vectors: max |Δφ| %.3g rad, |Δw|/w %.3g\n",
              clustered_count, worst_clustered.phase, worst_clustered.weight);
}

TEST(KnownAnswers, FloatHotPath) {
  Worst worst;
  int sparse_checked = 0;
  for (std::size_t i = 1; i < vectors().size(); ++i) {
    const JsonValue& v = vectors()[i];
    const auto bd = v.at("b").complexes();
    const std::vector<std::complex<float>> b(bd.begin(), bd.end());
    const std::string where = "line " + std::to_string(i + 1);
    const auto eig = min_eigen<float>(b);
    ASSERT_TRUE(eig.converged) << where;
    const double lambda = v.at("lambda_min").number;
    EXPECT_NEAR(eig.lambda, lambda, 2e-6 * eig.scale) << where;
    worst.lambda = std::max(worst.lambda, std::abs(eig.lambda - lambda) / eig.scale);
    const double b0 = bd[0].real();
    const double bias_b0 = v.at("bias_b0_for_eps_1e-2_b0").number;
    const double l0 = min_eigen_zero_diagonal<float>(b);
    EXPECT_NEAR(1e-2 * b0 - l0, bias_b0, 2e-6 * eig.scale) << where;
    worst.bias = std::max(worst.bias, std::abs(1e-2 * b0 - l0 - bias_b0) / b0);
    // Returns: float resolves what is well separated and not too weak (resolution ~ 1e-2 rad).
    if (v.has("returns_phase")) {
      const auto phase = v.at("returns_phase").numbers();
      const auto weight = v.at("returns_weight").numbers();
      const double wmax = *std::max_element(weight.begin(), weight.end());
      const double wmin = *std::min_element(weight.begin(), weight.end());
      if (min_separation(phase) < 0.5 || wmin < 0.2 * wmax) continue;
      const auto r = pisarenko<float>(b);
      ASSERT_EQ(r.count, static_cast<int>(phase.size())) << where << " " << to_string(r.status);
      for (std::size_t k = 0; k < phase.size(); ++k) {
        EXPECT_LT(circular_distance(r.phase[k], phase[k]), 1e-4) << where;
        EXPECT_NEAR(r.weight[k], weight[k], 1e-4 * b0) << where;
        worst.phase = std::max(worst.phase, circular_distance(r.phase[k], phase[k]));
        worst.weight = std::max(worst.weight, std::abs(r.weight[k] - weight[k]) / weight[k]);
      }
      if (v.has("uniform_lambda")) {
        const double u = v.at("uniform_lambda").number;
        EXPECT_NEAR(r.uniform_lambda, u, 2e-6 * eig.scale) << where;
        worst.uniform = std::max(worst.uniform, std::abs(r.uniform_lambda - u) / eig.scale);
      }
      ++sparse_checked;
    }
  }
  EXPECT_GT(sparse_checked, 60);
  std::printf("float: %d sparse vectors checked\n", sparse_checked);
  worst.print("float");
}

}  // namespace
}  // namespace tofpipe::core
