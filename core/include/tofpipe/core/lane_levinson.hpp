// One Levinson pass on A₀ − x·I for many pixels at once, one pixel per lane of a GCC vector: the
// SIMD step that core::bias_batch (bias_batch.cpp) and calibration::fast_bias (fast_bias.cpp)
// both run inside their eigen brackets, and core::christoffel_mass_batch (christoffel.cpp) once per
// pixel for its reflection coefficients. A₀ is the lane's Hermitian Toeplitz matrix B with a zero
// diagonal (b_0 never enters: λ_min(B) = b_0 + λ_min(A₀)), and x a per-lane shift.
//
// The recursion is levinson_shifted's (toeplitz.cpp) with b_0 = 0, in the same float operations
// and the same order (Δ_k: each complex product formed and then added; κ = −Δ_k/E_{k−1}; E_k =
// E_{k−1}(1 − |κ|²)), so each lane follows the scalar recursion step by step up to rounding:
// g++ fuses multiply-adds (-ffp-contract=fast, its C++ default) in each as it sees fit, and
// lane_levinson_test finds E_k bit-identical for m ≤ 3 and > 95 % of them at m = 4..8, the rest
// within a few ulps of the scale. Two further differences that no caller sees: E_0 = −x, which is
// levinson_shifted's 0 − x but for the sign of a zero (callers only compare E_k with 0 and form
// e_lo − e_hi with e_lo > 0), and a lane that fails goes on with E = 1 (harmless values; only its
// first failed order is reported).
//
// Header-only, templated on the vector type and the order (both callers use 16 lanes, one
// AVX-512 register of floats); GCC vector extensions only, no intrinsics and no other headers.
#pragma once

#include <array>

namespace tofpipe::core {

/// One pass over all lanes of V (a GCC `float __attribute__((vector_size(...)))` type).
template <int M, class V>
struct LaneLevinsonPass {
  using Mask = decltype(V{} < V{});  ///< the matching signed-integer lane mask
  /// Prediction errors E_0..E_M at the lane's shift (orders after a failure: harmless values).
  std::array<V, M + 1> error;
  /// First order k with E_k ≤ 0 or non-finite; −1: A₀ − x·I positive definite.
  Mask failed;
  /// min_k (x + E_k/‖a_k‖²), ‖a_k‖² with a_0 = 1: the Newton upper bound of λ_min(A₀)
  /// (Cybenko & Van Loan; min_eigen's). Meaningful where positive definite.
  V newton;
  /// x + 1/Σ_k ‖a_k‖²/E_k: Newton from the left on det(A₀ − λI) = Π_k E_k(λ) (dE_k/dλ =
  /// −‖a_k‖²), a lower bound of λ_min(A₀). Meaningful where positive definite, and only filled
  /// by lane_levinson<M, true>.
  V lower;
  /// Re, Im κ_k at index k = 1..M (index 0 unused): only filled by lane_levinson<M, …, true>
  /// (christoffel_mass_batch: the Szegő recursion of the predictor values).
  std::array<V, M + 1> reflection_r, reflection_i;
};

/// Levinson on A₀ − x·I per lane: br[k], bi[k] = Re, Im b_k of every lane (k = 1..M; [0] is not
/// read), x the lanes' shifts. WithLower also forms LaneLevinsonPass::lower (one multiply-add per
/// order and two divisions more), WithReflection keeps κ_k. noexcept, allocation-free, no branches
/// on lane values. Static (internal linkage), as the two former per-file copies were: GCC then
/// keeps one out-of-line copy per file and calls it knowing which registers it clobbers; as a
/// shared weak symbol, g++ 12 -O3 emitted ~100 more instructions in each of fast_bias's solve<M>
/// bracket loops, and declared `inline` it inlined all three passes (+25 % code).
template <int M, bool WithLower, class V, bool WithReflection = false>
static void lane_levinson(const std::array<V, M + 1>& br, const std::array<V, M + 1>& bi, V x,
                          LaneLevinsonPass<M, V>& out) noexcept {
  using Mask = typename LaneLevinsonPass<M, V>::Mask;
  const V one = V{} + 1.0f;
  std::array<V, M + 1> ar{}, ai{};
  ar[0] = one;
  V error = -x;
  Mask positive = error > 0.0f;
  Mask failed = positive ? Mask{} - 1 : Mask{};
  out.error[0] = error;
  V newton = x + error;              // order 0: ‖a_0‖² = 1
  error = positive ? error : one;    // failed lanes go on harmlessly
  V norm2 = one;                     // ‖a_{k−1}‖²
  [[maybe_unused]] V inverse_sum{};  // Σ_{j<k} ‖a_j‖²/E_j (WithLower; 0 + x is x exactly)
  for (int k = 1; k <= M; ++k) {
    const V inverse = 1.0f / error;  // 1/E_{k−1}
    if constexpr (WithLower) inverse_sum += norm2 * inverse;
    // Δ_k = Σ_{l<k} b_{k−l} a_l (a_0 = 1).
    V dr = br[k], di = bi[k];
    for (int l = 1; l < k; ++l) {
      dr += br[k - l] * ar[l] - bi[k - l] * ai[l];
      di += br[k - l] * ai[l] + bi[k - l] * ar[l];
    }
    // −(1/E) is −1/E exactly (round to nearest is symmetric).
    const V minus_inverse = -inverse;
    const V kr = dr * minus_inverse, ki = di * minus_inverse;
    if constexpr (WithReflection) {
      out.reflection_r[k] = kr;
      out.reflection_i[k] = ki;
    }
    // a ← [a; 0] + κ [0; J conj(a)], in place from both ends (multiply_conj(κ, a) = (κr·ar +
    // κi·ai, κi·ar − κr·ai)).
    for (int l = 0, r = k; l <= r; ++l, --r) {
      const V alr = ar[l], ali = ai[l], arr = ar[r], ari = ai[r];
      ar[l] = alr + (kr * arr + ki * ari);
      ai[l] = ali + (ki * arr - kr * ari);
      if (l != r) {
        ar[r] = arr + (kr * alr + ki * ali);
        ai[r] = ari + (ki * alr - kr * ali);
      }
    }
    error *= 1.0f - (kr * kr + ki * ki);
    norm2 = ar[0] * ar[0] + ai[0] * ai[0];
    for (int l = 1; l <= k; ++l) norm2 += ar[l] * ar[l] + ai[l] * ai[l];
    out.error[k] = error;
    // Where positive definite every term is finite (|κ| < 1 keeps a bounded, ‖a_k‖² ≥ 1, 0 <
    // E_k ≤ −x), so the choice on NaN of this minimum does not matter there.
    const V bound = x + error / norm2;
    newton = newton < bound ? newton : bound;
    const Mask ok = (error > 0.0f) & ((error - error) == 0.0f);  // positive and finite
    failed = (positive & ~ok) ? Mask{} + k : failed;
    positive &= ok;
    error = positive ? error : one;
  }
  out.failed = positive ? Mask{} - 1 : failed;
  out.newton = newton;
  // The last term ‖a_M‖²·(1/E_M) here, so that without WithLower no division is spent on it.
  if constexpr (WithLower) out.lower = x + 1.0f / (inverse_sum + norm2 * (1.0f / error));
}

}  // namespace tofpipe::core
