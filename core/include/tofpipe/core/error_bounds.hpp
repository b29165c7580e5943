// Sharp bounds on the Poisson-smoothed density (seed 000, Sec. 5.2, after Karlsson & Georgiou
// 2013): for every non-negative h with moments b_0..b_m (b_j = ∫ h e^{+ijφ} dφ),
//
//   lower(θ) ≤ (P_r * h)(θ) ≤ upper(θ),    P_r(φ) = (1/2π) (1 − r²) / |1 − r e^{iφ}|²,
//
// and both bounds are attained by some such h (they are sharp).
//
// Derivation used here (equivalent to the Weyl-disk / Szegő-polynomial form, but in terms of B
// only). With c = r e^{−iθ} and the Carathéodory function F(z) = ∫ (1 + z e^{iφ})/(1 − z e^{iφ}) h
// = b₀ + 2 Σ_{k≥1} b_k z^k, 2π (P_r * h)(θ) = Re F(c). The Gram matrix of the functions
// e^{−ijφ} (j = 0..m) and e^{iφ}/(e^{iφ} − conj c) under h is positive semi-definite; its entries
// are B-entries and affine functions of x = F(c):
//   T_{jk} = b_{k−j},  G_{j,g} = a_j + v_j x,  a_j = Σ_{n<j} c^n b_{n−j} + c^j b₀/2,  v_j = c^j/2,
//   G_{g,g} = Re x / (1 − r²).
// The Schur complement turns G ⪰ 0 into the disk |x − x_c| ≤ ρ with
//   x_c = (κ − β)/γ,  ρ² = (|κ − β|² − αγ)/γ²,  κ = 1/(2(1 − r²)),
//   α = a*T⁻¹a, β = v*T⁻¹a, γ = v*T⁻¹v,
// so 2π·bounds = Re x_c ∓ ρ. error_bounds_test checks this against a brute-force linear program
// over discretized densities.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

/// Per-pixel data for the bounds: the moments of unit mass b/b₀ and the Cholesky factor of
/// T = (b_{k−j}/b₀). The bounds are homogeneous of degree 1 in b, so smoothed_bounds works at
/// unit mass and multiplies by b₀: float's range then holds for any b₀ (ρ², γ² are of order
/// b₀^{±2}: at b₀ = 1e25 the bounds were the trivial ones, at 1e-25 the confidence was 1).
template <class T>
struct SmoothedBoundsModel {
  int m = 0;
  PixelStatus status = PixelStatus::bad_parameter;
  T r = 0;                                                 ///< Poisson kernel parameter in (0, 1)
  T b0 = 0;                                                ///< total mass [units of b]
  std::array<Complex<T>, kMaxSize> b{};                    ///< b_j / b₀ (b[0] = 1)
  std::array<Complex<T>, kMaxSize * kMaxSize> cholesky{};  ///< L (row-major), T/b₀ = L L*
};

template <class T>
struct SmoothedBounds {
  T lower = 0;  ///< [units of b per rad]
  T upper = 0;
};

/// Poisson kernel P_r(φ) [1/rad].
template <class T>
T poisson_kernel(T r, T phase_rad) noexcept;

/// Status: ok; bad_parameter (m ∉ 1..kMaxOrder or r ∉ (0, 1)); no_signal (b₀ ≤ 0 or not finite);
/// invalid_measurement (B not positive definite: no non-negative h has these moments). For every
/// non-ok status the bounds are the trivial ones valid for any mass b₀ (or 0 if b₀ ≤ 0):
/// [b₀ (1 − r) / (2π (1 + r)), b₀ (1 + r) / (2π (1 − r))].
template <class T>
SmoothedBoundsModel<T> smoothed_bounds_prepare(std::span<const Complex<T>> b, T r) noexcept;

/// Bounds at one phase θ [rad]. O(m²).
template <class T>
SmoothedBounds<T> smoothed_bounds(const SmoothedBoundsModel<T>& model, T theta_rad) noexcept;

/// The confidence of BatchSolver (lower / upper at θ, clamped to [0, 1]; 0 where the bounds do
/// not exist or upper ≤ 0 or lower < 0) for many pixels: pixel p has b_j = (re[j][p], im[j][p])
/// (im[0] ignored), θ = phase[p] [rad]. 16 pixels per SIMD pass through the operations of
/// smoothed_bounds_prepare + smoothed_bounds, with T = L D L* in place of T = L L* (the same
/// pivots, no square roots) and cos/sin by a vector polynomial: results differ from the scalar
/// path by rounding only (error_bounds_test compares within 1e-3 and prints the worst seen). The
/// bounds need B biased (λ_min ≥ ε·b₀): in the same pass B − relative_shift·b₀·I is factored, and
/// where that fails (or b₀ ≤ 0, not finite) not_proven[p] = 1 and confidence[p] = 0 — the caller
/// biases those pixels and takes the scalar path. Returns false, writing nothing, on inconsistent
/// spans or m outside 1..kMaxOrder. noexcept, allocation-free.
bool smoothed_confidence_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                               const std::array<std::span<const float>, kMaxSize>& im,
                               std::span<const float> phase, float r, float relative_shift,
                               std::span<float> confidence,
                               std::span<std::uint8_t> not_proven) noexcept;

/// How BatchSolver biases (BatchParams::relative_bias, bias_mode).
struct ConfidenceBiasing {
  float relative_bias = float(kDefaultRelativeBias);
  BiasMode mode = BiasMode::raise_b0;
};

/// As above, but the pixels that fail the Prop. 1 test and have b₀ > 0 (finite) are biased here
/// — bias_batch (toeplitz.hpp), 16 per SIMD pass, equal to bias<float> up to rounding — and their
/// confidence is taken on the biased moments: BatchSolver::confidence_at for every pixel, with no
/// scalar fallback left to the caller. biased[p] = 1 for the pixels biased here (information
/// only; confidence[p] is final for every p). Same return / span rules; noexcept, allocation-free.
bool smoothed_confidence_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                               const std::array<std::span<const float>, kMaxSize>& im,
                               std::span<const float> phase, float r, float relative_shift,
                               const ConfidenceBiasing& biasing, std::span<float> confidence,
                               std::span<std::uint8_t> biased) noexcept;

/// Bounds on θ_n = 2π n / N (the transient-frame grid, MeseFrameEvaluator's phases): per-pixel
/// confidence bands. lower.size() = upper.size() = N ≥ 1; returns false otherwise.
template <class T>
bool smoothed_bounds_frame(const SmoothedBoundsModel<T>& model, std::span<T> lower,
                           std::span<T> upper) noexcept;

}  // namespace tofpipe::core
