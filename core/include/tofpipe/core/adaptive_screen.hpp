// Screening step of adaptive's model selection (BatchSolver, Method::adaptive): decides, from
// numbers the MESE batch computes anyway, which pixels select_model would certainly send to the
// MESE under adaptive's policy ("diffuse, or sparse with more than K_max returns"), so that only
// the remaining candidates pay for the full per-pixel select_model (eigen solve + K-return fits,
// ≈ 3 µs per pixel).
//
// Why it is exact (no pixel is sent to the MESE that select_model would keep):
// select_model keeps a pixel (single_return / sparse with K' ≤ K_max returns) only when a fit of
// K' ≤ K_max Diracs with weights w_k > 0 (Eq. 4, free uniform u = b₀ − Σw) has the residual
// ‖r‖² = Σ_{j=1..m} |b_j − Σ_k w_k e^{ijφ_k}|² ≤ τ = (σ²/2)(ν + s·√(2ν)), ν = 2(m − order) ≤
// 2(m − 1), order ≥ 1 (model_selection.cpp). Write B = T_w + u·I + R with T_w the Toeplitz matrix
// of the Diracs (PSD, rank K') and R the Toeplitz matrix of r (zero diagonal). Then, with
// n = K_max + 1 and B_n the leading n×n section:
//   λ_min(B_n) ≤ λ_min((T_w)_n) + u + ‖R_n‖ = u + ‖R_n‖   ((T_w)_n is singular: rank K' < n)
//   λ_min(B)   ≥ λ_min(T_w) + u − ‖R‖    ≥ u − ‖R‖       (T_w ⪰ 0 because w > 0)
// so λ_min(B_n) − λ_min(B) ≤ ‖R_n‖ + ‖R‖ ≤ Σ_j c_j |r_j| ≤ ‖c‖·√τ, by the symbol bound
// ‖R‖ ≤ 2 Σ_j |r_j| (‖R_2‖ = |r_1| exactly) and Cauchy–Schwarz. A pixel with
//   L − U > ‖c‖·√τ_max  (+ a float margin),
// L ≤ λ_min(B_n) and U ≥ λ_min(B), has no such fit: select_model calls it diffuse or sparse with
// more than K_max returns, both MESE under the policy. Bounds used:
//   L = b₀ − |b₁| (n = 2, exact), else 1 / tr(B_n⁻¹) = 1 / Σ_{k<n} ‖a_k‖² / E_k (Levinson: B_n⁻¹ =
//       Σ_k a_k a_k* / E_k, and λ_min ≥ 1 / Σ 1/λ_i);
//   U = q₀ / ‖q‖², the Rayleigh quotient of B at the MESE's own q = B⁻¹e₀ (q*Bq = q₀), so
//       λ_min(B) ≤ U ≤ E_m = 1/q₀ (evaluated as b₀p₀/‖p‖² with the MESE's p = b₀q: no float
//       underflow).
// K_max = 1 (the default at m = 3) has a second, usually sharper test on the residual itself:
// for one Dirac, min_{w ≥ 0, φ} Σ_j |b_j − w e^{ijφ}|² = Σ|b_j|² − max_φ (Re P(φ))² / m with
// P(φ) = Σ_j b_j e^{−ijφ}, and |P| ≤ Σ_j |b_j|, so Σ|b_j|² − (Σ_j |b_j|)² / m > τ_max rules out
// every accepted single-return fit.
// The screen also requires b₀ > the no-signal level of select_model and B positive definite (so
// select_model's status would be ok: λ_min > 0 > −η). Pixels select_model would flag
// numerical_failure (eigen iteration cap) cannot be recognised here; the screen sends them to
// the MESE unflagged. core/tests/adaptive_screen_test.cpp compares with select_model.
#pragma once

#include <cstdint>
#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/mese.hpp"

namespace tofpipe::core {

struct AdaptiveScreenOptions {
  int m = 0;                   ///< harmonics (1..kMaxOrder); m < 2 or K_max ≥ m: no screening
  int max_sparse_returns = 1;  ///< K_max: sparse fits with more returns go to the MESE
  /// σ of one complex moment (σ² = E|n_j|²), select_model's ModelSelectionOptions::noise_sigma.
  float noise_sigma = 0;
  float no_signal_factor = 3;  ///< select_model's defaults (ModelSelectionOptions<float>)
  float fit_sigmas = 4;
};

/// to_mese[p] = 1 where select_model provably sends pixel p to the MESE under the policy above,
/// else 0 (run select_model). Pixel p has b_j = (re[j][p], im[j][p]) (im[0] ignored) and
/// models[p] = mese_prepare of those moments (unbiased; mese_prepare_batch). Returns false and
/// writes nothing when the spans have inconsistent lengths. noexcept, allocation-free.
bool adaptive_screen(const AdaptiveScreenOptions& options,
                     const std::array<std::span<const float>, kMaxSize>& re,
                     const std::array<std::span<const float>, kMaxSize>& im,
                     std::span<const MeseModel<float>> models,
                     std::span<std::uint8_t> to_mese) noexcept;

}  // namespace tofpipe::core
