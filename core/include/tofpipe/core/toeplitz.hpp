// Hermitian Toeplitz machinery for trigonometric moments (seed 000, Sec. 3–4.3, 5.1).
// Every function here is O(m²) (or O(m²) per iteration), allocation-free and noexcept.
// T is float (hot path) or double (reference path); both are instantiated in toeplitz.cpp.
#pragma once

#include <array>
#include <span>

#include "tofpipe/core/conventions.hpp"

namespace tofpipe::core {

/// Output of the Levinson–Durbin recursion on B = (b_{j-k}), size n = m + 1.
template <class T>
struct Levinson {
  int m = 0;                       ///< order (number of non-zero harmonics)
  bool positive_definite = false;  ///< Prop. 1: b0 > 0 and all |κ_k| < 1
  int failed_at = -1;              ///< first k with |κ_k| ≥ 1 (or 0 if b0 ≤ 0); -1 if none
  std::array<Complex<T>, kMaxOrder> reflection{};  ///< κ_1..κ_m at index 0..m-1
  std::array<T, kMaxSize> prediction_error{};  ///< E_0 = b0, E_k = E_{k-1}(1 - |κ_k|²), k = 0..m
  /// Monic forward predictor a (Szegő polynomial coefficients) of order m: a[0] = 1.
  std::array<Complex<T>, kMaxSize> predictor{};
  /// q = B⁻¹ e₀ = a / E_m (the vector in MESE Eq. 2; e₀ᵀ B⁻¹ e₀ = q[0] = 1 / E_m).
  /// Filled only when positive_definite; zero otherwise.
  std::array<Complex<T>, kMaxSize> q{};
  /// ‖a_k‖² of the order-k predictor, k = 0..m (= −dE_k/dλ for B − λI, Cybenko–Van Loan).
  std::array<T, kMaxSize> predictor_norm2{};
};

// Sign convention: with Δ_k = Σ_{l=0}^{k-1} b_{k-l} a_l, κ_k = −Δ_k / E_{k-1} and
// a^{(k)} = [a^{(k-1)}; 0] + κ_k · [0; J conj(a^{(k-1)})], so that B_{k+1} a^{(k)} = E_k e₀.

/// Levinson–Durbin on b[0..m]. Stops early (positive_definite = false, failed_at set) when B is
/// not positive definite; the fields up to that order are still filled.
template <class T>
Levinson<T> levinson(std::span<const Complex<T>> b) noexcept;

/// Levinson–Durbin on B − shift·I (b0 replaced by b0 − shift). Used by the eigen solver and by
/// Pisarenko (the order-K predictor of B − λ_min I is a kernel vector). Same early stop as above.
template <class T>
Levinson<T> levinson_shifted(std::span<const Complex<T>> b, T shift) noexcept;

/// Proposition 1 test: B positive definite ⇔ b0 > 0 and every |κ_k| < 1.
template <class T>
bool is_positive_definite(std::span<const Complex<T>> b) noexcept;

/// Smallest eigenvalue of B and a unit-norm eigenvector (Cybenko–Van Loan: Newton / bisection on
/// the Levinson prediction error of B − λI). Converged = false if the iteration cap was hit
/// (λ is then the best bracket midpoint and still finite).
template <class T>
struct MinEigen {
  T lambda = 0;
  std::array<Complex<T>, kMaxSize> vector{};  ///< c with B c = λ c, ‖c‖ = 1
  int multiplicity_hint = 1;                  ///< > 1 when λ_min is (numerically) repeated
  int iterations = 0;
  bool converged = false;
  /// Degree K of the kernel polynomial: the smallest order at which the recursion on B − λI
  /// degenerates (section_excess[K] ≤ tolerance). vector = zero-padded order-K predictor / norm.
  /// multiplicity_hint = m + 1 − K.
  int order = 0;
  T lower = 0;  ///< B − lower·I was verified positive definite (λ_min > lower)
  T upper = 0;  ///< λ_min ≤ upper (Newton bound or a failed Levinson run)
  T scale = 0;  ///< |b0| + 2 Σ|b_j| ≥ ‖B‖₂: all tolerances are relative to it
  /// ρ_k = E_k(lower) / ‖a_k(lower)‖², k = 0..m: Rayleigh quotient of the zero-padded order-k
  /// predictor minus `lower`; an upper bound of λ_min(B_{k+1}) − lower. Small ρ_k ⇔ k returns
  /// (plus a uniform part) explain the first k harmonics already. Evidence for model selection.
  std::array<T, kMaxSize> section_excess{};
};
template <class T>
MinEigen<T> min_eigen(std::span<const Complex<T>> b) noexcept;

/// Default relative tolerance (× scale) below which the recursion counts as degenerate at order
/// K < m (repeated λ_min, fewer returns than m). It is the numerical resolution of Pisarenko:
/// returns whose section excess falls below it merge.
template <class T>
constexpr T default_degeneracy_tolerance() noexcept {
  return sizeof(T) >= 8 ? T(1e-11) : T(2e-5);
}

/// As above with an explicit degeneracy tolerance (relative to MinEigen::scale).
template <class T>
MinEigen<T> min_eigen(std::span<const Complex<T>> b, T relative_degeneracy_tolerance) noexcept;

/// λ_min of B with its main diagonal set to zero (Sec. 4.3). b[0] is ignored.
template <class T>
T min_eigen_zero_diagonal(std::span<const Complex<T>> b) noexcept;

/// ε default of Sec. 6: λ_min ≥ 4·10⁻³·b0.
inline constexpr double kDefaultRelativeBias = 4e-3;

/// Single biasing owner (the calibration node biases, the range stage only checks): a pixel whose
/// B − (1 − kBiasAcceptance)·ε·b₀·I is positive definite counts as biased already. bias() raises
/// λ_min to ε·b₀ exactly in exact arithmetic; the float moments it hands on (rounding ≈ 1e-7·‖B‖,
/// ‖B‖ ≤ (2m + 1)·b₀, i.e. ≲ 2e-6·b₀ = 5e-4·ε·b₀ at ε = 4e-3) can land just below the boundary,
/// and re-biasing them would be an eigen solve per pixel that moves λ_min by ≤ 1e-3·ε·b₀ = 4e-6·b₀,
/// far below any noise level. Used by BatchSolver (MESE, adaptive, confidence) and the range
/// interval of range/.
inline constexpr double kBiasAcceptance = 1e-3;

enum class BiasMode : unsigned char {
  raise_b0,        ///< b0 := ε − λ_min(B with zero diagonal)  (Sec. 4.3)
  scale_harmonics  ///< keep b0, scale b1..bm by s ∈ (0,1] so that λ_min(B) = ε
};

/// Result of biasing: whether anything changed, and the smallest eigenvalue afterwards.
template <class T>
struct BiasResult {
  bool changed = false;
  T lambda_min_before = 0;
  T lambda_min_after = 0;
  T scale = 1;  ///< scale applied to b1..bm (scale_harmonics), else 1
};

/// Biasing (Sec. 4.3): if λ_min(B) < ε (ε = relative_epsilon · b0), modify b in place so that
/// λ_min = ε. Only changes b when needed. Uses λ_min(B) = b0 + λ_min(A₀) and
/// λ_min(b0·I + s·A₀) = b0 + s·λ_min(A₀) (s ≥ 0), so s = (b0 − ε)/(−λ_min(A₀)) in closed form.
/// scale_harmonics falls back to raise_b0 when b0 ≤ ε; with b0 ≤ 0, ε = relative_epsilon ·
/// (−λ_min(A₀)) (the estimate_b0 rule).
template <class T>
BiasResult<T> bias(std::span<Complex<T>> b, T relative_epsilon = T(kDefaultRelativeBias),
                   BiasMode mode = BiasMode::raise_b0) noexcept;

/// Pixels per SIMD pass of bias_batch (lanes of a GCC vector).
inline constexpr int kBiasBatchLanes = 16;

/// bias<float>(b, relative_epsilon, mode) for every pixel of `pixels` (b[0..m] each, in place),
/// results[i] for pixels[i]. The eigen solve λ_min(A₀) runs kBiasBatchLanes pixels per Levinson
/// pass (bias_batch.cpp); each lane repeats min_eigen's bracket iteration on its own numbers, so
/// results equal bias<float>'s up to rounding of the vectorised recursion. Returns false (nothing
/// done) for m outside 0..kMaxOrder or results.size() != pixels.size().
bool bias_batch(int m, std::span<std::array<Complex<float>, kMaxSize>> pixels,
                float relative_epsilon, BiasMode mode,
                std::span<BiasResult<float>> results) noexcept;

/// Estimate b0 when it was not measured (Sec. 4.3): b0 = ε − λ_min(A₀), A₀ = B with zero
/// diagonal, with ε = relative_epsilon · (−λ_min(A₀)) — the uniform part is a fixed fraction of
/// the harmonics' own scale, so b0 = (1 + relative_epsilon)·(−λ_min(A₀)) and λ_min(B) = ε
/// afterwards. b[0] is ignored on input; writes b[0] and returns it (0 for bad input).
template <class T>
T estimate_b0(std::span<Complex<T>> b, T relative_epsilon = T(kDefaultRelativeBias)) noexcept;

}  // namespace tofpipe::core
