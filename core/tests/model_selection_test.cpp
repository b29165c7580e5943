// Model selection (MISSION.md "model no more than a scene needs"): single return / sparse /
// diffuse decided from the Toeplitz spectrum and confirmed by the Eq. 4 fit residual, on
// synthetic scenes with noise of known σ. Seed 000: Thm. 2 (sparse ⇔ singular), Sec. 5.1.
#include "tofpipe/core/model_selection.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "toeplitz_reference.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using testing::cd;

/// Moments of a wrapped Gaussian lobe of weight w, mean μ, width s [rad]: w e^{ijμ} e^{−j²s²/2}.
std::vector<cd> lobe(int m, double w, double mu, double s, double uniform) {
  std::vector<cd> b(m + 1);
  for (int j = 0; j <= m; ++j) b[j] = w * std::exp(-0.5 * j * j * s * s) * std::polar(1.0, j * mu);
  b[0] += uniform;
  return b;
}

void add_noise(std::vector<cd>& b, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> g(0, sigma / std::sqrt(2.0));
  b[0] = cd(b[0].real() + g(rng), 0);
  for (std::size_t j = 1; j < b.size(); ++j) b[j] += cd(g(rng), g(rng));
}

/// Garbage moments: random magnitudes over 1e-30..1e30 (float-safe 1e-18..1e18), random signs
/// of b0, exact zeros, a few huge harmonics — the inputs a broken sensor can produce.
struct Tally {
  int right = 0, total = 0;
  double rate() const { return total ? double(right) / total : 0; }
};

template <class T>
ModelDecision<T> decide(const std::vector<cd>& bd, double sigma) {
  const std::vector<Complex<T>> b(bd.begin(), bd.end());
  ModelSelectionOptions<T> options;
  options.noise_sigma = T(sigma);
  return select_model<T>(b, options);
}

template <class T>
void run_scenes(double snr, Tally& single, Tally& sparse, Tally& diffuse, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, kTwoPi);
  for (int m = 2; m <= kMaxOrder; ++m) {
    const double sigma = 1.0 / snr;  // b0 ≈ 1
    {                                // one return plus a little ambient light
      const double p = u(rng);
      auto b = testing::sparse_moments(m, std::vector<double>{p}, std::vector<double>{0.9}, 0.1);
      add_noise(b, sigma, rng);
      const auto d = decide<T>(b, sigma);
      ++single.total;
      single.right += d.model == SceneModel::single_return && d.returns == 1;
    }
    if (m >= 3) {  // two well separated returns (direct + mirror)
      const double p = u(rng);
      auto b = testing::sparse_moments(m, std::vector<double>{p, p + 2.0},
                                       std::vector<double>{0.6, 0.35}, 0.05);
      add_noise(b, sigma, rng);
      const auto d = decide<T>(b, sigma);
      ++sparse.total;
      sparse.right += d.model == SceneModel::sparse && d.returns == 2;
    }
    {  // diffuse interreflection: a broad lobe over ambient light
      auto b = lobe(m, 0.7, u(rng), 0.9, 0.3);
      add_noise(b, sigma, rng);
      const auto d = decide<T>(b, sigma);
      ++diffuse.total;
      diffuse.right += d.model == SceneModel::diffuse;
    }
  }
}

template <class T>
void expect_rates(double snr, std::uint32_t seed, const char* what) {
  std::mt19937 rng(seed);
  Tally single, sparse, diffuse;
  for (int trial = 0; trial < 40; ++trial) run_scenes<T>(snr, single, sparse, diffuse, rng);
  std::printf("%s SNR %.0f: single %.3f, sparse %.3f, diffuse %.3f\n", what, snr, single.rate(),
              sparse.rate(), diffuse.rate());
  EXPECT_GE(single.rate(), 0.9) << what << " SNR " << snr;
  EXPECT_GE(sparse.rate(), 0.9) << what << " SNR " << snr;
  EXPECT_GE(diffuse.rate(), 0.9) << what << " SNR " << snr;
}

TEST(ModelSelection, FloatHotPathSeparatesSingleSparseDiffuse) {
  expect_rates<float>(70, 31, "float");
  expect_rates<float>(300, 32, "float");
}

TEST(ModelSelection, DoubleReference) {
  expect_rates<double>(300, 33, "double");
}

TEST(ModelSelection, NoiseFreeExactCases) {
  for (int m = 1; m <= kMaxOrder; ++m) {
    const auto single =
        testing::sparse_moments(m, std::vector<double>{1.0}, std::vector<double>{1.0});
    EXPECT_EQ(decide<double>(single, 0).model, SceneModel::single_return) << m;
    const auto flat = lobe(m, 0.0, 0.0, 1.0, 1.0);
    const auto d = decide<double>(flat, 0);
    EXPECT_EQ(d.model, SceneModel::diffuse);
    EXPECT_EQ(d.returns, 0);
    if (m >= 3) {
      const auto three = testing::sparse_moments(m, std::vector<double>{0.5, 2.0, 4.0},
                                                 std::vector<double>{1.0, 0.5, 0.25}, 0.2);
      const auto d3 = decide<double>(three, 0);
      if (m == 3) {
        // m returns + uniform light: any PD B is that (Thm. 2 on B − λ_min I); nothing singles
        // out sparsity, so the cheapest *honest* model is the diffuse one.
        EXPECT_EQ(d3.model, SceneModel::diffuse);
      } else {
        EXPECT_EQ(d3.model, SceneModel::sparse) << m;
        EXPECT_EQ(d3.returns, 3) << m;
        EXPECT_NEAR(d3.uniform, 0.2, 1e-9);
        EXPECT_EQ(d3.candidate_order, 3);
        // The accepted fit is handed over: exact phases/weights, and the same fit on demand.
        ASSERT_EQ(d3.fit.count, 3);
        const double truth[3] = {0.5, 2.0, 4.0}, weight[3] = {1.0, 0.5, 0.25};
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(d3.fit.phase[k], truth[k], 1e-9);
          EXPECT_NEAR(d3.fit.weight[k], weight[k], 1e-9);
        }
        const auto again = pisarenko_fit<double>(three, d3.lambda_min, d3.kernel_shift, 3);
        ASSERT_EQ(again.count, 3);
        EXPECT_NEAR(again.phase[1], 2.0, 1e-9);
      }
      // Without uniform light the same m returns sit on the PSD boundary: sparse.
      const auto boundary = testing::sparse_moments(3, std::vector<double>{0.5, 2.0, 4.0},
                                                    std::vector<double>{1.0, 0.5, 0.25}, 0.0);
      EXPECT_EQ(decide<double>(boundary, 0).model, SceneModel::sparse);
    }
  }
}

TEST(ModelSelection, EvidenceAndFlags) {
  std::mt19937 rng(34);
  // No signal: b0 below 3σ.
  std::vector<cd> dark{cd(0.01), cd(0.004, 0.001), cd(-0.002, 0.0)};
  const auto d = decide<float>(dark, 0.01);
  EXPECT_EQ(d.model, SceneModel::no_signal);
  EXPECT_EQ(d.status, PixelStatus::no_signal);
  const std::vector<cd> zero(5, cd(0));
  EXPECT_EQ(decide<float>(zero, 0).model, SceneModel::no_signal);
  // Far outside the moment cone (|b1| > b0): flagged invalid with its evidence.
  const std::vector<cd> bad{cd(1.0), cd(1.5, 0.0), cd(0.2, 0.1)};
  const auto di = decide<double>(bad, 0.01);
  EXPECT_EQ(di.status, PixelStatus::invalid_measurement);
  EXPECT_LT(di.lambda_min, -di.noise_floor);
  // Evidence is populated and consistent.
  auto b = testing::sparse_moments(6, std::vector<double>{2.0}, std::vector<double>{1.0}, 0.0);
  add_noise(b, 1.0 / 100, rng);
  const auto ds = decide<float>(b, 1.0 / 100);
  EXPECT_EQ(ds.model, SceneModel::single_return);
  EXPECT_NEAR(ds.noise_floor, 3.0 / 100 * std::sqrt(13.0), 1e-6);
  EXPECT_LE(ds.section_excess[1], ds.noise_floor);
  EXPECT_LE(ds.fit_residual2, ds.fit_threshold2);
  EXPECT_EQ(ds.tested_order, 1);
  const std::vector<cd> nan{cd(1), cd(std::nan(""), 0)};
  EXPECT_EQ(decide<double>(nan, 0.01).status, PixelStatus::invalid_measurement);
  const std::vector<cd> too_short{cd(1)};
  EXPECT_EQ(decide<double>(too_short, 0.01).status, PixelStatus::bad_parameter);
}

TEST(ModelSelection, ScaleInvariantFloat) {
  const auto base = testing::sparse_moments(6, std::vector<double>{1.0, 3.5},
                                            std::vector<double>{0.6, 0.4}, 0.05);
  for (double factor : {1e-25, 1.0, 1e25}) {
    std::vector<cd> b = base;
    for (auto& x : b) x *= factor;
    const auto d = decide<float>(b, 1e-3 * factor);
    EXPECT_EQ(d.model, SceneModel::sparse) << factor;
    EXPECT_EQ(d.returns, 2) << factor;
    EXPECT_TRUE(std::isfinite(d.fit_residual2) && std::isfinite(d.fit_threshold2));
    EXPECT_NEAR(d.uniform / factor, 0.05, 1e-3) << factor;
  }
}

// SNR 10: decisions are statistical guesses, but every output stays finite and consistent.
TEST(ModelSelection, LowSnrStaysBounded) {
  std::mt19937 rng(35);
  std::uniform_real_distribution<double> u(0, kTwoPi);
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % kMaxOrder;
    auto b = trial % 2 ? lobe(m, 0.7, u(rng), 0.9, 0.3)
                       : testing::sparse_moments(m, std::vector<double>{u(rng)},
                                                 std::vector<double>{1.0});
    add_noise(b, 0.1, rng);
    const auto d = decide<float>(b, 0.1);
    EXPECT_TRUE(std::isfinite(d.lambda_min) && std::isfinite(d.uniform) &&
                std::isfinite(d.fit_residual2) && std::isfinite(d.noise_floor));
    EXPECT_GE(d.returns, 0);
    EXPECT_LE(d.returns, m);
    EXPECT_EQ(d.returns > 0, d.model == SceneModel::single_return || d.model == SceneModel::sparse);
    if (d.lambda_min < -d.noise_floor) {
      EXPECT_EQ(d.status, PixelStatus::invalid_measurement);
    }
  }
}

TEST(Fuzz, SelectModelNeverProducesNaN) {
  std::mt19937 rng(36);
  for (int trial = 0; trial < 3000; ++trial) {
    const int m = 1 + trial % kMaxOrder;
    const auto b = testing::garbage<float>(rng, m);
    ModelSelectionOptions<float> options;
    options.noise_sigma = trial % 3 == 0 ? 0.0f : std::abs(b[0].real()) * 0.01f;
    const auto d = select_model<float>(b, options);
    ASSERT_TRUE(std::isfinite(d.lambda_min) && std::isfinite(d.uniform) &&
                std::isfinite(d.noise_floor) && std::isfinite(d.fit_residual2) &&
                std::isfinite(d.fit_threshold2))
        << trial;
    ASSERT_GE(d.returns, 0);
    ASSERT_LE(d.returns, m);
  }
}

}  // namespace
}  // namespace tofpipe::core

namespace tofpipe::core {
namespace {

/// A capped decision (ModelSelectionOptions::max_returns = K_max < m) is the uncapped one for
/// every pixel whose uncapped decision came from fits of order ≤ K_max, and otherwise one that
/// keeps no fit (adaptive hands such pixels to the MESE). Scenes: 1–3 Diracs, lobes, Dirac + tail,
/// flat light, raw and biased, SNR 30..3000, m = 2..8, every K_max < m (float hot path).
TEST(ModelSelection, ReturnCapKeepsEveryDecisionOfAtMostKMaxReturns) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0, kTwoPi), w(0.1, 1.0), unit(0, 1);
  int same = 0, capped = 0, stopped_early = 0, total = 0, loose_same = 0, loose_total = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int m = 2 + trial % (kMaxOrder - 1);
    const double snr = std::pow(10.0, 1.5 + 2.0 * unit(rng));
    std::vector<cd> b;
    switch (trial % 5) {
      case 0:
      case 1: {
        const int k = 1 + trial % 3;
        std::vector<double> phases, weights;
        for (int r = 0; r < k; ++r) {
          phases.push_back(u(rng));
          weights.push_back(w(rng));
        }
        b = testing::sparse_moments(m, phases, weights, 0.05 * unit(rng));
        break;
      }
      case 2:
        b = lobe(m, 0.7, u(rng), 0.2 + unit(rng), 0.3 * unit(rng));
        break;
      case 3: {  // a Dirac and the interreflection tail right behind it (the corner)
        const double p = u(rng);
        b = testing::sparse_moments(m, std::vector<double>{p}, std::vector<double>{0.6}, 0.02);
        const auto tail = lobe(m, 0.4, p + 0.4, 0.35, 0);
        for (int j = 0; j <= m; ++j) b[j] += tail[j];
        break;
      }
      default:
        b = lobe(m, 0.05, u(rng), 2.5, 0.9);  // nearly flat
    }
    const double sigma = std::abs(b[0]) / snr;
    add_noise(b, sigma, rng);
    std::vector<Complex<float>> bf(b.begin(), b.end());
    if (trial % 2 == 0)
      bias<float>(std::span<Complex<float>>(bf.data(), bf.size()), 4e-3f * 1.01f,
                  BiasMode::raise_b0);
    ModelSelectionOptions<float> options;
    options.noise_sigma = float(sigma);
    const ModelDecision<float> full = select_model<float>(bf, options);
    {  // λ_min to 1e-3·η (adaptive's setting): the same decision unless a number sits at a
       // threshold
      ModelSelectionOptions<float> loose = options;
      loose.eigen_tolerance = 1e-3f;
      const ModelDecision<float> d = select_model<float>(bf, loose);
      ++loose_total;
      loose_same += d.model == full.model && d.returns == full.returns && d.status == full.status;
      EXPECT_LE(std::abs(d.lambda_min - full.lambda_min), 1e-3f * full.noise_floor + 1e-6f * d.b0);
    }
    for (int cap = 1; cap < m; ++cap) {
      options.max_returns = cap;
      const ModelDecision<float> d = select_model<float>(bf, options);
      ++total;
      const bool kept_full =
          (full.model == SceneModel::single_return || full.model == SceneModel::sparse) &&
          full.tested_order >= 1 && full.tested_order <= cap;
      if (kept_full || full.model == SceneModel::no_signal) {
        ++same;
        EXPECT_EQ(d.model, full.model) << "trial " << trial << " m " << m << " cap " << cap;
        EXPECT_EQ(d.returns, full.returns) << "trial " << trial;
        EXPECT_EQ(d.status, full.status) << "trial " << trial;
        for (int k = 0; k < full.fit.count; ++k) {
          EXPECT_EQ(d.fit.phase[k], full.fit.phase[k]) << "trial " << trial;
          EXPECT_EQ(d.fit.weight[k], full.fit.weight[k]) << "trial " << trial;
        }
        continue;
      }
      ++capped;
      // Nothing of ≤ cap returns explains the pixel: MESE-bound, and the same status (an
      // early stop never reports the numerical failure of a bracket it did not run out).
      const bool mese_bound =
          d.model == SceneModel::diffuse || (d.model == SceneModel::sparse && d.returns > cap);
      EXPECT_TRUE(mese_bound) << "trial " << trial << " m " << m << " cap " << cap << " model "
                              << to_string(d.model) << " returns " << d.returns;
      if (full.status != PixelStatus::numerical_failure) {
        EXPECT_EQ(d.status, full.status) << "trial " << trial;
      }
      stopped_early += d.beyond_max_returns && d.lambda_min != full.lambda_min;
    }
  }
  std::printf("return cap: %d of %d decisions as uncapped, %d MESE-bound (%d stopped early)\n",
              same, total, capped, stopped_early);
  std::printf("eigen tolerance 1e-3 eta: %d of %d decisions unchanged\n", loose_same, loose_total);
  EXPECT_GE(loose_same, loose_total * 98 / 100);
  EXPECT_GT(same, total / 5);
  EXPECT_GT(stopped_early, capped / 4);  // the cap is what makes adaptive fast at m = 4
}

}  // namespace
}  // namespace tofpipe::core
