// lane_levinson (lane_levinson.hpp), the SIMD Levinson pass of bias_batch and fast_bias, against
// the scalar levinson_shifted<float> on A₀ − x·I (A₀ = B with b_0 = 0) lane by lane: the same
// prediction errors E_k to rounding (Cybenko & Van Loan: their signs count the eigenvalues below
// x), the same first failed order, min_eigen's Newton upper bound min_k (x + E_k/‖a_k‖²), and the
// lower bound x + 1/Σ_k ‖a_k‖²/E_k (Newton from the left on det(A₀ − λI) = Π_k E_k) checked against
// λ_min(A₀) from min_eigen_zero_diagonal<double>.
#include "tofpipe/core/lane_levinson.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

using cd = Complex<double>;
using cf = Complex<float>;
typedef float V16 __attribute__((vector_size(16 * sizeof(float))));
typedef float V8 __attribute__((vector_size(8 * sizeof(float))));

/// A lane's zero-diagonal moments b_1..b_m: 1..3 unit-ish returns plus noise.
std::vector<cf> random_harmonics(std::mt19937& rng, int m) {
  std::uniform_real_distribution<double> phase(0.0, kTwoPi), weight(0.2, 1.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<cd> b(m + 1, cd(0.0));
  const int returns = 1 + static_cast<int>(rng() % 3);
  for (int k = 0; k < returns; ++k) {
    const double w = weight(rng), p = phase(rng);
    for (int j = 1; j <= m; ++j) b[j] += std::polar(w, j * p);
  }
  std::vector<cf> out(m + 1, cf(0.0f));
  for (int j = 1; j <= m; ++j) out[j] = cf(b[j] + cd(noise(rng), noise(rng)));
  return out;
}

template <int M, class V>
void check_against_scalar(std::uint32_t seed) {
  constexpr int kLanes = sizeof(V) / sizeof(float);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int positive_definite = 0, failed = 0, borderline = 0, compared = 0, identical = 0;
  for (int pass = 0; pass < 200; ++pass) {
    std::vector<std::vector<cf>> lane(kLanes);
    std::array<V, M + 1> br{}, bi{};
    V x{};
    std::vector<double> lambda(kLanes);
    for (int l = 0; l < kLanes; ++l) {
      lane[l] = random_harmonics(rng, M);
      std::vector<cd> b(M + 1);
      for (int j = 0; j <= M; ++j) b[j] = cd(lane[l][j]);
      lambda[l] = min_eigen_zero_diagonal<double>(b);
      // Shifts around λ_min(A₀): below (positive definite), near, above (fails at some order).
      x[l] = float(lambda[l] * (0.5 + 1.5 * unit(rng)));
      for (int j = 1; j <= M; ++j) {
        br[j][l] = lane[l][j].real();
        bi[j][l] = lane[l][j].imag();
      }
    }
    LaneLevinsonPass<M, V> with_lower, without_lower;
    lane_levinson<M, true>(br, bi, x, with_lower);
    lane_levinson<M, false>(br, bi, x, without_lower);
    for (int l = 0; l < kLanes; ++l) {
      const std::string where = "M=" + std::to_string(M) + " pass " + std::to_string(pass) +
                                " lane " + std::to_string(l) + " x=" + std::to_string(x[l]);
      const Levinson<float> want = levinson_shifted<float>(lane[l], x[l]);
      // The same operations in the same order, but g++ fuses multiply-adds (-ffp-contract=fast,
      // its C++ default) where it sees fit in each of the two, so they agree to rounding: a few
      // ε of the matrix's scale |x| + 2Σ|b_j|.
      double scale = std::abs(double(x[l]));
      for (int j = 1; j <= M; ++j) scale += 2.0 * std::abs(cd(lane[l][j]));
      const double tolerance = 16 * std::numeric_limits<float>::epsilon() * scale;
      const int failed_at = with_lower.failed[l];
      ASSERT_EQ(int(without_lower.failed[l]), failed_at) << where;
      const int want_failed_at = want.positive_definite ? -1 : want.failed_at;
      if (failed_at != want_failed_at) {
        // Only where E_k at the earlier of the two orders is zero to rounding.
        const int k = failed_at < 0        ? want_failed_at
                      : want_failed_at < 0 ? failed_at
                                           : std::min(failed_at, want_failed_at);
        EXPECT_LT(std::abs(want.prediction_error[k]), tolerance) << where << " k=" << k;
        ++borderline;
        continue;
      }
      // At the failed order E_k = E_{k−1}(1 − |κ_k|²) with |κ_k| ≥ 1 amplifies the rounding of
      // a small E_{k−1}: there only its sign (≤ 0, i.e. the equal failed order) is compared.
      const int last = failed_at < 0 ? M : failed_at - 1;
      for (int k = 0; k <= last; ++k) {
        EXPECT_NEAR(with_lower.error[k][l], want.prediction_error[k], tolerance)
            << where << " k=" << k;
        EXPECT_EQ(without_lower.error[k][l], with_lower.error[k][l]) << where << " k=" << k;
        ++compared;
        identical += with_lower.error[k][l] == want.prediction_error[k];
      }
      if (failed_at >= 0) {
        ++failed;
        // A failure: a leading block of A₀ − x·I is indefinite, so x > λ_min (interlacing).
        EXPECT_GT(double(x[l]), lambda[l] - 1e-5) << where;
        continue;
      }
      ++positive_definite;
      EXPECT_LT(double(x[l]), lambda[l] + 1e-5) << where;  // positive definite: x < λ_min
      float newton = x[l] + want.prediction_error[0] / want.predictor_norm2[0];
      for (int k = 1; k <= M; ++k)
        newton = std::min(newton, x[l] + want.prediction_error[k] / want.predictor_norm2[k]);
      EXPECT_NEAR(with_lower.newton[l], newton, tolerance) << where;
      EXPECT_EQ(without_lower.newton[l], with_lower.newton[l]) << where;
      // Bounds of λ_min(A₀) (float rounding allowance: a few ε·Σ2|b_j|, Σ2|b_j| ≤ 6·M here).
      const double allowance = 64 * std::numeric_limits<float>::epsilon() * M;
      EXPECT_GE(double(with_lower.newton[l]), lambda[l] - allowance) << where;
      EXPECT_LE(double(with_lower.lower[l]), lambda[l] + allowance) << where;
      EXPECT_GE(with_lower.lower[l], x[l]) << where;  // the lower bound improves on x
    }
  }
  EXPECT_GT(positive_definite, 200 * kLanes / 10);  // both outcomes really were exercised
  EXPECT_GT(failed, 200 * kLanes / 10);
  EXPECT_LT(borderline, 200 * kLanes / 100);
  std::printf(
      "M=%d, %d lanes: %d positive definite, %d failed, %d borderline; E_k %d of %d "
      "bit-identical to levinson_shifted\n",
      M, kLanes, positive_definite, failed, borderline, identical, compared);
}

TEST(LaneLevinson, MatchesScalarLevinsonLaneByLane) {
  check_against_scalar<1, V16>(1);
  check_against_scalar<3, V16>(3);
  check_against_scalar<4, V16>(4);
  check_against_scalar<8, V16>(8);
  check_against_scalar<4, V8>(48);  // any lane count (templated on the vector type)
}

TEST(LaneLevinson, OrderZeroAndNonFiniteShifts) {
  // M = 0: E_0 = −x; positive definite iff x < 0, Newton bound x + E_0 = 0, lower bound
  // x + 1/(1/E_0) = 0 up to the rounding of the two divisions.
  std::array<V16, 1> br{}, bi{};
  V16 x{};
  for (int l = 0; l < 16; ++l) x[l] = float(l) - 8.0f;
  LaneLevinsonPass<0, V16> at;
  lane_levinson<0, true>(br, bi, x, at);
  for (int l = 0; l < 16; ++l) {
    EXPECT_EQ(at.error[0][l], -x[l]) << l;
    EXPECT_EQ(int(at.failed[l]), x[l] < 0.0f ? -1 : 0) << l;
    if (x[l] < 0.0f) {
      EXPECT_EQ(at.newton[l], 0.0f) << l;
      EXPECT_NEAR(at.lower[l], 0.0f, 2 * std::numeric_limits<float>::epsilon() * -x[l]) << l;
    }
  }
  // A shift of −∞ (a Gershgorin start that overflowed) or NaN fails, never passes as positive
  // definite, and leaves the other lanes alone.
  std::array<V16, 3> br2{}, bi2{};
  V16 x2{};
  for (int l = 0; l < 16; ++l) {
    br2[1][l] = 0.5f;
    bi2[2][l] = 0.25f;
    x2[l] = -2.0f;
  }
  x2[3] = -std::numeric_limits<float>::infinity();
  x2[7] = std::numeric_limits<float>::quiet_NaN();
  LaneLevinsonPass<2, V16> at2;
  lane_levinson<2, true>(br2, bi2, x2, at2);
  for (int l = 0; l < 16; ++l) {
    if (l == 3 || l == 7) {
      EXPECT_GE(int(at2.failed[l]), 0) << l;
      continue;
    }
    EXPECT_EQ(int(at2.failed[l]), -1) << l;
    EXPECT_EQ(at2.error[2][l], at2.error[2][0]) << l;
    EXPECT_EQ(at2.lower[l], at2.lower[0]) << l;
  }
}

}  // namespace
}  // namespace tofpipe::core
