// christoffel_mass (christoffel.hpp): the largest mass a return at φ can carry given b_0..b_m.
// Checked against (1) the closed form for one Dirac plus a uniform part (Sherman–Morrison:
// μ(φ₀) = w + u/(m + 1)), (2) a dense solve of s*B⁻¹s (toeplitz_reference.hpp), (3) the bound it
// is: no measure with these moments has more mass at φ, and every true return is below it, and
// (4) the SIMD batch against the scalar function, including the refused inputs.
#include "tofpipe/core/christoffel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "toeplitz_reference.hpp"

namespace tofpipe::core {
namespace {

using testing::cd;
constexpr double kPi = std::numbers::pi;

double dense_mass(std::span<const cd> b, double phase) {
  const int n = static_cast<int>(b.size());
  std::vector<cd> s(n);
  for (int j = 0; j < n; ++j) s[j] = std::polar(1.0, j * phase);
  const std::vector<cd> x = testing::dense_solve(testing::dense_toeplitz(b), s);
  cd quad = 0;
  for (int j = 0; j < n; ++j) quad += std::conj(s[j]) * x[j];
  return 1.0 / quad.real();
}

template <class T>
std::vector<std::complex<T>> as(std::span<const cd> b) {
  std::vector<std::complex<T>> out(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) out[j] = std::complex<T>(b[j]);
  return out;
}

TEST(Christoffel, OneDiracPlusUniformIsItsWeightPlusTheUniformShare) {
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (double phi : {0.0, 0.7, 2.9, 5.5}) {
      const double w = 0.8, u = 0.3;
      const std::vector<double> phases{phi}, weights{w};
      const std::vector<cd> b = testing::sparse_moments(m, phases, weights, u);
      const double want = w + u / (m + 1);
      EXPECT_NEAR(christoffel_mass<double>(b, phi), want, 1e-12) << "m=" << m << " phi=" << phi;
      const auto bf = as<float>(b);
      EXPECT_NEAR(christoffel_mass<float>(bf, float(phi)), want, 2e-5) << "m=" << m;
      // Away from the Dirac (beyond the resolution 2π/(m+1)) only uniform light is left there,
      // and less mass is allowed than at the Dirac.
      EXPECT_LT(christoffel_mass<double>(b, phi + kPi), want) << "m=" << m;
    }
  }
}

TEST(Christoffel, EqualsTheDenseQuadraticForm) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> phase(0, 2 * kPi), weight(0.05, 1.0);
  double worst_double = 0, worst_float = 0;
  for (int m = 1; m <= kMaxOrder; ++m) {
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<double> phases(1 + trial % 4), weights(phases.size());
      for (std::size_t k = 0; k < phases.size(); ++k) {
        phases[k] = phase(rng);
        weights[k] = weight(rng);
      }
      const std::vector<cd> b = testing::sparse_moments(m, phases, weights, 0.1 + 0.02 * trial);
      const double at = phase(rng);
      const double want = dense_mass(b, at);
      const double b0 = b[0].real();
      worst_double = std::max(worst_double, std::abs(christoffel_mass<double>(b, at) - want) / b0);
      worst_float =
          std::max(worst_float,
                   std::abs(double(christoffel_mass<float>(as<float>(b), float(at))) - want) / b0);
    }
  }
  std::printf("worst |mu - dense| / b0: double %.3g, float %.3g\n", worst_double, worst_float);
  EXPECT_LT(worst_double, 1e-12);
  EXPECT_LT(worst_float, 1e-4);
}

TEST(Christoffel, BoundsEveryReturnAndIsAttained) {
  // Every return of a measure with these moments has at most μ at its phase (here: the true
  // returns of two Diracs + uniform), and μ(φ) is attained: B − μ s s* is singular (PSD boundary).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> phase(0, 2 * kPi), weight(0.1, 1.0);
  for (int m = 2; m <= kMaxOrder; ++m) {
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<double> phases{phase(rng), phase(rng)}, weights{weight(rng), weight(rng)};
      const std::vector<cd> b = testing::sparse_moments(m, phases, weights, 0.05);
      for (int k = 0; k < 2; ++k)
        EXPECT_GE(christoffel_mass<double>(b, phases[k]), weights[k] * (1 - 1e-12)) << m;
      const double at = phase(rng);
      const double mu = christoffel_mass<double>(b, at);
      std::vector<cd> rest = b;
      for (int j = 0; j <= m; ++j) rest[j] -= mu * std::polar(1.0, j * at);
      const auto eig = testing::hermitian_eigen(testing::dense_toeplitz(rest));
      EXPECT_NEAR(eig.values.front(), 0.0, 1e-9 * b[0].real()) << "m=" << m;
      EXPECT_GT(eig.values[2], 1e-9 * b[0].real()) << "m=" << m;  // each value appears twice
    }
  }
}

TEST(Christoffel, RefusesWhatHasNoPositiveDefiniteMoments) {
  const std::vector<cd> dirac =
      testing::sparse_moments(3, std::vector<double>{1.0}, std::vector<double>{1.0});  // singular B
  EXPECT_EQ(christoffel_mass<double>(dirac, 1.0), 0.0);
  std::vector<cd> negative =
      testing::sparse_moments(3, std::vector<double>{1.0}, std::vector<double>{1.0}, 0.2);
  negative[0] = -negative[0];
  EXPECT_EQ(christoffel_mass<double>(negative, 1.0), 0.0);
  std::vector<cd> nan =
      testing::sparse_moments(3, std::vector<double>{1.0}, std::vector<double>{1.0}, 0.2);
  EXPECT_EQ(christoffel_mass<double>(nan, std::nan("")), 0.0);
  nan[2] = cd(std::nan(""), 0);
  EXPECT_EQ(christoffel_mass<double>(nan, 1.0), 0.0);
  EXPECT_EQ(christoffel_mass<double>(std::span<const cd>(nan.data(), 1), 1.0), 0.0);
}

TEST(Christoffel, ScalesWithTheMomentsAtAnyMagnitude) {
  const std::vector<cd> b =
      testing::sparse_moments(4, std::vector<double>{0.4, 2.0}, std::vector<double>{1.0, 0.5}, 0.1);
  const auto bf = as<float>(b);
  const float base = christoffel_mass<float>(bf, 0.4f);
  ASSERT_GT(base, 0.0f);
  for (int e : {-100, -60, 60, 100}) {
    std::vector<std::complex<float>> scaled = bf;
    for (auto& v : scaled) v *= std::ldexp(1.0f, e);
    EXPECT_FLOAT_EQ(christoffel_mass<float>(scaled, 0.4f), std::ldexp(base, e)) << e;
  }
}

TEST(Christoffel, BatchMatchesTheScalarFunction) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> phase(0, 2 * kPi), weight(0.05, 1.0), level(-20, 20);
  for (int m = 1; m <= kMaxOrder; ++m) {
    const std::size_t n = 37;  // two full passes and a partial one
    std::vector<std::vector<std::complex<float>>> pixels(n);
    for (std::size_t p = 0; p < n; ++p) {
      std::vector<double> phases(1 + p % 3), weights(phases.size());
      for (std::size_t k = 0; k < phases.size(); ++k) {
        phases[k] = phase(rng);
        weights[k] = weight(rng);
      }
      std::vector<cd> b = testing::sparse_moments(m, phases, weights, 0.02 * double(p % 5));
      for (auto& v : b) v *= std::pow(2.0, level(rng));
      pixels[p] = as<float>(b);
    }
    pixels[5][0] = -pixels[5][0];                    // b₀ < 0
    pixels[9][m] = {std::nanf(""), 0.0f};            // not finite
    pixels[12] = as<float>(testing::sparse_moments(  // a lone Dirac: B singular
        m, std::vector<double>{1.0}, std::vector<double>{1.0}));
    std::vector<std::vector<float>> re(m + 1, std::vector<float>(n)), im = re;
    for (std::size_t p = 0; p < n; ++p)
      for (int j = 0; j <= m; ++j) {
        re[j][p] = pixels[p][j].real();
        im[j][p] = pixels[p][j].imag();
      }
    std::array<std::span<const float>, kMaxSize> re_spans{}, im_spans{};
    for (int j = 0; j <= m; ++j) {
      re_spans[j] = re[j];
      im_spans[j] = im[j];
    }
    constexpr int kPlanes = 2;
    std::vector<std::vector<float>> phases(kPlanes, std::vector<float>(n)),
        masses(kPlanes, std::vector<float>(n, -1.0f));
    std::vector<std::vector<std::uint8_t>> wants(kPlanes, std::vector<std::uint8_t>(n));
    for (int q = 0; q < kPlanes; ++q)
      for (std::size_t p = 0; p < n; ++p) {
        phases[q][p] = float(phase(rng));
        wants[q][p] = (p + q) % 4 != 0;
      }
    phases[0][20] = std::nanf("");
    std::vector<std::span<const float>> phase_spans(phases.begin(), phases.end());
    std::vector<std::span<const std::uint8_t>> want_spans(wants.begin(), wants.end());
    std::vector<std::span<float>> mass_spans(masses.begin(), masses.end());
    ASSERT_TRUE(christoffel_mass_batch(m, re_spans, im_spans, phase_spans, want_spans, mass_spans));
    for (int q = 0; q < kPlanes; ++q)
      for (std::size_t p = 0; p < n; ++p) {
        const float want = wants[q][p] ? christoffel_mass<float>(pixels[p], phases[q][p]) : 0.0f;
        const float b0 = std::abs(pixels[p][0].real());
        EXPECT_NEAR(masses[q][p], want, 2e-5f * b0) << "m=" << m << " q=" << q << " p=" << p;
        if (want == 0.0f) {
          EXPECT_EQ(masses[q][p], 0.0f) << "m=" << m << " p=" << p;
        }
      }
    // Inconsistent spans: nothing written.
    std::vector<std::span<float>> short_mass{std::span<float>(masses[0].data(), n - 1),
                                             mass_spans[1]};
    EXPECT_FALSE(
        christoffel_mass_batch(m, re_spans, im_spans, phase_spans, want_spans, short_mass));
  }
  const std::array<std::span<const float>, kMaxSize> none{};
  EXPECT_FALSE(christoffel_mass_batch(0, none, none, {}, {}, {}));
}

}  // namespace
}  // namespace tofpipe::core
