// Pisarenko estimate (seed 000, Theorem 2, Eq. 4, Sec. 5.1): exact recovery of K ≤ m Diracs
// (plus a uniform part), fewer returns than m (repeated λ_min), wrap-around, close returns,
// zero signal and noise.
#include "tofpipe/core/pisarenko.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "toeplitz_reference.hpp"

namespace tofpipe::core {
namespace {

using testing::cd;

double circular_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), kTwoPi);
  return std::min(d, kTwoPi - d);
}

/// Garbage moments: random magnitudes over 1e-30..1e30 (float-safe 1e-18..1e18), random signs
/// of b0, exact zeros, a few huge harmonics — the inputs a broken sensor can produce.
struct Scene {
  std::vector<double> phase, weight;
  double uniform = 0;
};

/// K phases at least `separation` apart on the circle, weights in [0.2, 1].
Scene random_scene(std::mt19937& rng, int returns, double separation, double uniform) {
  std::uniform_real_distribution<double> u(0, kTwoPi), w(0.2, 1.0);
  Scene s;
  s.uniform = uniform;
  for (int attempt = 0; static_cast<int>(s.phase.size()) < returns; ++attempt) {
    if (attempt % 1000 == 999) {  // blocked by an unlucky placement: start over
      s.phase.clear();
      s.weight.clear();
    }
    const double p = u(rng);
    bool ok = true;
    for (double q : s.phase) ok &= circular_distance(p, q) >= separation;
    if (ok) {
      s.phase.push_back(p);
      s.weight.push_back(w(rng));
    }
  }
  return s;
}

template <class T>
void expect_recovers(const Scene& s, int m, double phase_tol, double weight_tol, const char* what) {
  const auto bd = testing::sparse_moments(m, s.phase, s.weight, s.uniform);
  std::vector<Complex<T>> b(bd.begin(), bd.end());
  const auto r = pisarenko<T>(b);
  ASSERT_EQ(r.count, static_cast<int>(s.phase.size())) << what << " m=" << m;
  EXPECT_EQ(r.status, PixelStatus::ok) << what << " " << to_string(r.status);
  EXPECT_EQ(r.order, static_cast<int>(s.phase.size()));
  EXPECT_EQ(r.multiplicity, m + 1 - static_cast<int>(s.phase.size()));
  EXPECT_NEAR(r.uniform_lambda, s.uniform, weight_tol * (1 + s.uniform)) << what;
  EXPECT_NEAR(r.uniform_density * kTwoPi, r.uniform_lambda,
              1e-6 * (1 + std::abs(r.uniform_lambda)));
  std::vector<int> idx(s.phase.size());
  for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = static_cast<int>(k);
  std::sort(idx.begin(), idx.end(), [&](int x, int y) { return s.phase[x] < s.phase[y]; });
  for (int k = 0; k < r.count; ++k) {
    EXPECT_GE(r.phase[k], 0.0);
    EXPECT_LT(r.phase[k], kTwoPi);
    if (k > 0) {
      EXPECT_LT(r.phase[k - 1], r.phase[k]);
    }
    EXPECT_LT(circular_distance(r.phase[k], s.phase[idx[k]]), phase_tol) << what << " m=" << m;
    EXPECT_NEAR(r.weight[k], s.weight[idx[k]], weight_tol * s.weight[idx[k]]) << what << " m=" << m;
  }
  EXPECT_LT(r.max_radius_deviation, 1e3 * phase_tol);
  EXPECT_LT(r.residual, 10 * weight_tol);
}

TEST(Pisarenko, RecoversUpToMDiracsExactlyDouble) {
  std::mt19937 rng(21);
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int returns = 1; returns <= m; ++returns) {
      for (int trial = 0; trial < 4; ++trial) {
        const double uniform = trial % 2 ? 0.37 : 0.0;
        expect_recovers<double>(random_scene(rng, returns, 0.6, uniform), m, 1e-9, 1e-9, "double");
      }
    }
  }
}

TEST(Pisarenko, RecoversUpToMDiracsFloat) {
  std::mt19937 rng(22);
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int returns = 1; returns <= std::min(m, 5); ++returns) {
      for (int trial = 0; trial < 4; ++trial) {
        const double uniform = trial % 2 ? 0.2 : 0.0;
        expect_recovers<float>(random_scene(rng, returns, 0.9, uniform), m, 1e-4, 1e-4, "float");
      }
    }
  }
}

TEST(Pisarenko, PhaseAtTheWrapAround) {
  for (int m : {1, 3, 8}) {
    Scene s{{kTwoPi - 1e-6, 2.0}, {0.8, 0.4}, 0.1};
    if (m == 1) s = Scene{{kTwoPi - 1e-6}, {0.8}, 0.1};
    expect_recovers<double>(s, m, 1e-9, 1e-9, "wrap");
    // A phase of exactly 0 is reported as 0, never as 2π.
    Scene z{{0.0}, {1.0}, 0.0};
    const auto bd = testing::sparse_moments(m, z.phase, z.weight);
    const auto r = pisarenko<double>(bd);
    ASSERT_EQ(r.count, 1);
    EXPECT_LT(circular_distance(r.phase[0], 0.0), 1e-12);
    EXPECT_LT(r.phase[0], kTwoPi);
  }
}

TEST(Pisarenko, CloseReturnsResolveOrMergeGracefully) {
  const int m = 4;
  const double center = 1.0;
  // Resolvable in double, with the accuracy the conditioning allows (phase error ∝ 1/δ²).
  expect_recovers<double>(Scene{{center, center + 1e-3}, {0.6, 0.4}, 0.0}, m, 1e-8, 1e-5, "1e-3");
  expect_recovers<double>(Scene{{center, center + 1e-4}, {0.6, 0.4}, 0.0}, m, 1e-6, 1e-2, "1e-4");
  for (double separation : {1e-5, 1e-6, 1e-9}) {  // below the double resolution: one return
    const std::vector<double> p{center, center + separation}, w{0.6, 0.4};
    const auto bd = testing::sparse_moments(m, p, w);
    const auto r = pisarenko<double>(bd);
    ASSERT_EQ(r.count, 1) << separation;
    EXPECT_NEAR(r.weight[0], 1.0, 1e-9);
    EXPECT_LT(circular_distance(r.phase[0], center + 0.4 * separation), 1e-7);
    if (separation >= 1e-5) {
      EXPECT_EQ(r.status, PixelStatus::merged_returns);
    }
  }
  // Float: 1e-2 rad apart is below the float resolution; the output stays bounded and flagged.
  const std::vector<double> p{center, center + 1e-2}, w{0.5, 0.5};
  const auto bd = testing::sparse_moments(m, p, w);
  const std::vector<std::complex<float>> bf(bd.begin(), bd.end());
  const auto rf = pisarenko<float>(bf);
  ASSERT_EQ(rf.count, 1);
  EXPECT_EQ(rf.status, PixelStatus::merged_returns);
  EXPECT_LT(circular_distance(rf.phase[0], center + 5e-3), 1e-4);
  EXPECT_NEAR(rf.weight[0], 1.0f, 1e-4f);
}

TEST(Pisarenko, ZeroAndBadSignal) {
  const std::vector<cd> zero(5, cd(0));
  EXPECT_EQ(pisarenko<double>(zero).status, PixelStatus::no_signal);
  EXPECT_EQ(pisarenko<double>(zero).count, 0);
  std::vector<cd> tiny(5, cd(1e-18, -1e-18));
  tiny[0] = 0;
  EXPECT_EQ(pisarenko<double>(tiny).status, PixelStatus::no_signal);
  const std::vector<std::complex<float>> zf(9, {0, 0});
  EXPECT_EQ(pisarenko<float>(zf).status, PixelStatus::no_signal);
  const std::vector<cd> nan{cd(1), cd(std::nan(""), 0)};
  EXPECT_EQ(pisarenko<double>(nan).status, PixelStatus::invalid_measurement);
  const std::vector<cd> too_short{cd(1)};
  EXPECT_EQ(pisarenko<double>(too_short).status, PixelStatus::bad_parameter);
  // Pure uniform light: λ_min = b0, no sparse part.
  std::vector<cd> uniform(4, cd(0));
  uniform[0] = 2.0;
  const auto r = pisarenko<double>(uniform);
  EXPECT_EQ(r.count, 0);
  EXPECT_EQ(r.status, PixelStatus::no_return);
  EXPECT_NEAR(r.uniform_lambda, 2.0, 1e-14);
  EXPECT_NEAR(r.uniform_density, 2.0 / kTwoPi, 1e-14);
}

template <class T>
void noisy_case(double snr, std::mt19937& rng, int& invalid, int& total) {
  for (int m : {2, 4, 8}) {
    const Scene s = random_scene(rng, std::max(1, m / 2), 0.8, 0.0);
    auto bd = testing::sparse_moments(m, s.phase, s.weight);
    const double sigma = bd[0].real() / snr;
    std::normal_distribution<double> g(0, sigma / std::sqrt(2.0));
    for (int j = 1; j <= m; ++j) bd[j] += cd(g(rng), g(rng));
    const std::vector<Complex<T>> b(bd.begin(), bd.end());
    const auto r = pisarenko<T>(b);
    ++total;
    ASSERT_LE(r.count, m);
    ASSERT_TRUE(std::isfinite(r.uniform_lambda));
    ASSERT_TRUE(std::isfinite(r.residual));
    for (int k = 0; k < r.count; ++k) {
      ASSERT_TRUE(std::isfinite(r.phase[k]) && std::isfinite(r.weight[k]));
      EXPECT_GE(r.phase[k], 0);
      EXPECT_LT(r.phase[k], T(kTwoPi));
      EXPECT_GT(r.weight[k], 0);
      EXPECT_LT(r.weight[k], 4 * bd[0].real());
    }
    const bool indefinite = r.uniform_lambda < -1e-6 * r.scale;
    if (indefinite) {
      EXPECT_EQ(r.status, PixelStatus::invalid_measurement);
      ++invalid;
    }
    // The strongest true return is found within the noise-limited phase error.
    if (snr >= 70) {
      const auto strongest = std::max_element(s.weight.begin(), s.weight.end()) - s.weight.begin();
      double best = 10;
      for (int k = 0; k < r.count; ++k)
        best = std::min(best, circular_distance(r.phase[k], s.phase[strongest]));
      EXPECT_LT(best, 0.1) << "m=" << m;
    }
  }
}

TEST(Pisarenko, NoiseStaysBoundedAndIsFlagged) {
  std::mt19937 rng(23);
  for (double snr : {70.0, 10.0}) {
    int invalid = 0, total = 0;
    for (int trial = 0; trial < 30; ++trial) {
      noisy_case<double>(snr, rng, invalid, total);
      noisy_case<float>(snr, rng, invalid, total);
    }
    // Noise on perfectly sparse data makes B indefinite most of the time (Prop. 1).
    EXPECT_GT(invalid, total / 4) << "snr " << snr;
  }
}

// Moments of any magnitude (float overflows |b|² beyond ~1e19): same phases, scaled weights.
TEST(Pisarenko, ScaleInvariantWithoutOverflow) {
  const std::vector<double> p{0.7, 3.0}, w{0.8, 0.3};
  const auto bd = testing::sparse_moments(5, p, w, 0.1);
  const std::vector<std::complex<float>> unit(bd.begin(), bd.end());
  const auto reference = pisarenko<float>(unit);
  ASSERT_EQ(reference.count, 2);
  for (float factor : {1e-30f, 1e-12f, 1e12f, 1e30f}) {
    std::vector<std::complex<float>> b = unit;
    for (auto& x : b) x *= factor;
    const auto r = pisarenko<float>(b);
    ASSERT_EQ(r.count, 2) << factor;
    EXPECT_EQ(r.status, PixelStatus::ok) << factor;
    EXPECT_TRUE(std::isfinite(r.residual) && std::isfinite(r.residual_norm2));
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(r.phase[k], reference.phase[k], 1e-5f) << factor;
      EXPECT_NEAR(r.weight[k] / factor, reference.weight[k], 1e-5f) << factor;
    }
    EXPECT_NEAR(r.uniform_lambda / factor, 0.1f, 1e-5f) << factor;
  }
}

TEST(Fuzz, PisarenkoNeverProducesNaN) {
  std::mt19937 rng(24);
  for (int trial = 0; trial < 3000; ++trial) {
    const int m = 1 + trial % kMaxOrder;
    const auto bf = testing::garbage<float>(rng, m);
    const auto bd = testing::garbage<double>(rng, m);
    const auto rf = pisarenko<float>(bf);
    const auto rd = pisarenko<double>(bd);
    ASSERT_LE(rf.count, m);
    ASSERT_LE(rd.count, m);
    ASSERT_TRUE(std::isfinite(rf.uniform_lambda) && std::isfinite(rf.residual) &&
                std::isfinite(rf.max_radius_deviation));
    ASSERT_TRUE(std::isfinite(rd.uniform_lambda) && std::isfinite(rd.residual));
    for (int k = 0; k < rf.count; ++k) {
      ASSERT_TRUE(std::isfinite(rf.phase[k]) && std::isfinite(rf.weight[k])) << trial;
      ASSERT_GE(rf.phase[k], 0.0f);
      ASSERT_LT(rf.phase[k], float(kTwoPi));
      ASSERT_GT(rf.weight[k], 0.0f);
    }
    for (int k = 0; k < rd.count; ++k) {
      ASSERT_TRUE(std::isfinite(rd.phase[k]) && std::isfinite(rd.weight[k])) << trial;
      ASSERT_GT(rd.weight[k], 0.0);
    }
  }
}

}  // namespace
}  // namespace tofpipe::core
