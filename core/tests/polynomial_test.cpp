// Aberth–Ehrlich roots of complex polynomials up to degree 2·kMaxOrder (Pisarenko: degree m,
// MESE critical points: degree 2m, seed 000 Sec. 5.1 / 5.3).
#include "tofpipe/core/polynomial.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace tofpipe::core {
namespace {

template <class T>
std::vector<Complex<T>> from_roots(const std::vector<Complex<T>>& roots, Complex<T> lead) {
  std::vector<Complex<T>> c{lead};
  for (const auto& r : roots) {
    std::vector<Complex<T>> next(c.size() + 1);
    for (std::size_t k = 0; k < c.size(); ++k) {
      next[k + 1] += c[k];
      next[k] -= r * c[k];
    }
    c = next;
  }
  return c;
}

/// Max over expected roots of the distance to the nearest computed root (and vice versa).
template <class T>
double match_error(const std::vector<Complex<T>>& expected, std::span<const Complex<T>> got) {
  double worst = 0;
  for (const auto& e : expected) {
    double best = 1e300;
    for (const auto& g : got) best = std::min(best, double(std::abs(e - g)));
    worst = std::max(worst, best);
  }
  for (const auto& g : got) {
    double best = 1e300;
    for (const auto& e : expected) best = std::min(best, double(std::abs(e - g)));
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(PolynomialRoots, RandomUnitCircleAndGeneralRootsDouble) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, kTwoPi), r(0.3, 1.7);
  for (int degree = 1; degree <= kMaxPolynomialDegree; ++degree) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<std::complex<double>> roots(degree);
      for (auto& z : roots) z = std::polar(trial % 2 ? r(rng) : 1.0, u(rng));
      // Keep roots separated so that the condition number is moderate.
      bool close = false;
      for (int i = 0; i < degree; ++i)
        for (int j = i + 1; j < degree; ++j) close |= std::abs(roots[i] - roots[j]) < 0.15;
      if (close) continue;
      const auto c = from_roots(roots, std::complex<double>(0.7, -0.4));
      std::array<std::complex<double>, kMaxPolynomialDegree> out{};
      const int n = polynomial_roots<double>(c, out);
      ASSERT_EQ(n, degree);
      EXPECT_LT(match_error(roots, std::span<const std::complex<double>>(out.data(), n)), 1e-9)
          << "degree " << degree;
      for (int i = 0; i < n; ++i) EXPECT_LT(std::abs(polynomial_eval<double>(c, out[i])), 1e-10);
    }
  }
}

TEST(PolynomialRoots, FloatUnitCircle) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> u(0, float(kTwoPi));
  for (int degree = 1; degree <= kMaxOrder; ++degree) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<std::complex<float>> roots(degree);
      for (int k = 0; k < degree; ++k)
        roots[k] = std::polar(1.0f, float(kTwoPi) * k / degree + u(rng) * 0.2f);
      const auto c = from_roots(roots, std::complex<float>(1));
      std::array<std::complex<float>, kMaxPolynomialDegree> out{};
      ASSERT_EQ(polynomial_roots<float>(c, out), degree);
      EXPECT_LT(match_error(roots, std::span<const std::complex<float>>(out.data(), degree)), 1e-4);
    }
  }
}

TEST(PolynomialRoots, DeflatesZeroLeadingAndTrailingCoefficients) {
  // p(z) = z² (z − 2)(z + i), written with two zero leading coefficients.
  const auto core = from_roots<double>({{2, 0}, {0, -1}, {0, 0}, {0, 0}}, {1, 0});
  std::vector<std::complex<double>> c = core;
  c.push_back(0);
  c.push_back(0);
  std::array<std::complex<double>, kMaxPolynomialDegree> out{};
  ASSERT_EQ(polynomial_roots<double>(c, out), 4);
  EXPECT_LT(match_error<double>({{2, 0}, {0, -1}, {0, 0}, {0, 0}},
                                std::span<const std::complex<double>>(out.data(), 4)),
            1e-14);
  const std::vector<std::complex<double>> constant{{3, 0}, {0, 0}};
  EXPECT_EQ(polynomial_roots<double>(constant, out), 0);
  const std::vector<std::complex<double>> empty;
  EXPECT_EQ(polynomial_roots<double>(empty, out), 0);
  const std::vector<std::complex<double>> bad{{1, 0}, {std::nan(""), 0}};
  EXPECT_EQ(polynomial_roots<double>(bad, out), -1);
  const std::vector<std::complex<double>> too_high(kMaxPolynomialDegree + 2, {1, 0});
  EXPECT_EQ(polynomial_roots<double>(too_high, out), -1);
}

TEST(PolynomialRoots, DoubleAndClusteredRootsConvergeGracefully) {
  // Double root at e^{0.3i}, a cluster 1e-6 apart, and a simple root: the multiple root is
  // ill-conditioned (error ~ sqrt(eps)), but the solver must converge and stay bounded.
  const std::complex<double> d = std::polar(1.0, 0.3);
  const std::vector<std::complex<double>> roots{d, d, std::polar(1.0, 2.0),
                                                std::polar(1.0, 2.0 + 1e-6), std::polar(1.0, 4.0)};
  const auto c = from_roots(roots, std::complex<double>(1));
  std::array<std::complex<double>, kMaxPolynomialDegree> out{};
  ASSERT_EQ(polynomial_roots<double>(c, out), 5);
  EXPECT_LT(match_error(roots, std::span<const std::complex<double>>(out.data(), 5)), 1e-6);
  // Quadruple root: eps^{1/4} accuracy, no NaN.
  const std::vector<std::complex<double>> quad(4, std::polar(1.0, -1.0));
  const auto cq = from_roots(quad, std::complex<double>(2));
  const int nq = polynomial_roots<double>(cq, out);
  ASSERT_EQ(nq, 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(std::isfinite(out[i].real()) && std::isfinite(out[i].imag()));
    EXPECT_LT(std::abs(out[i] - quad[0]), 1e-3);
  }
}

TEST(PolynomialRoots, EvalIsHorner) {
  const std::vector<std::complex<double>> c{{1, 0}, {0, 2}, {-3, 0}};  // 1 + 2i z − 3 z²
  const std::complex<double> z(0.5, -1);
  EXPECT_LT(std::abs(polynomial_eval<double>(c, z) -
                     (1.0 + std::complex<double>(0, 2) * z - 3.0 * z * z)),
            1e-15);
}

}  // namespace
}  // namespace tofpipe::core
