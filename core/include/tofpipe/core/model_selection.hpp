// Per-pixel model selection, "model no more than a scene needs" (MISSION.md): choose the
// cheapest model that explains the moments within the caller's noise level —
//   single return  →  sparse (K ≤ m returns, Pisarenko, seed 000 Sec. 5.1)  →  diffuse (MESE, Eq.
//   2)
// — from the Toeplitz spectrum: λ_min(B) and the section excesses ρ_k (Rayleigh quotient of the
// order-k Levinson predictor of B − λ_min I), confirmed by the residual of the K-return fit of
// Eq. 4. Returns the decision with the numbers it rests on. noexcept, allocation-free; float is
// the hot path, double the reference.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::core {

enum class SceneModel : std::uint8_t {
  no_signal = 0,      ///< b0 at the noise floor: nothing to model
  single_return = 1,  ///< one Dirac (+ uniform): closed-form phase, cheapest
  sparse = 2,         ///< 2..m Diracs (+ uniform): Pisarenko
  diffuse = 3,        ///< not explained by ≤ m−1 returns and not on the PSD boundary: MESE
};

constexpr std::string_view to_string(SceneModel model) noexcept {
  switch (model) {
    case SceneModel::no_signal:
      return "no_signal";
    case SceneModel::single_return:
      return "single_return";
    case SceneModel::sparse:
      return "sparse";
    case SceneModel::diffuse:
      return "diffuse";
  }
  return "unknown";
}

template <class T>
struct ModelSelectionOptions {
  /// Noise of one complex moment, σ² = E|n_j|² (units of b; real and imaginary parts σ/√2
  /// each). 0 means noise-free: the rounding floor of T is used instead.
  T noise_sigma = 0;
  /// Eigenvalue noise floor η = noise_factor · σ · √(2m+1): the standard deviation of the noise
  /// symbol n_0 + 2 Re Σ n_j e^{ijφ} is σ√(2m+1), and the Toeplitz eigenvalues move by at most
  /// the symbol's maximum.
  T noise_factor = T(3);
  /// b0 ≤ no_signal_factor · σ ⇒ no_signal.
  T no_signal_factor = T(3);
  /// A K-return fit is accepted if its residual ‖b_{1..m} − model‖² ≤ (σ²/2)(ν + fit_sigmas·√(2ν)),
  /// ν = 2(m − K) degrees of freedom (χ²_ν mean + fit_sigmas standard deviations).
  T fit_sigmas = T(4);
  /// Return cap K_max (adaptive's BatchParams::adaptive_max_sparse_returns): 0 = m, no cap.
  /// With 1 ≤ K_max < m only fits of order ≤ K_max are tested, and a pixel whose candidate
  /// order is provably above K_max is decided `diffuse` with beyond_max_returns = true as soon as
  /// the eigen bracket proves it, without converging λ_min (docs/conventions.md §7, "Model
  /// selection with a return cap"). Every other decision is the uncapped one.
  int max_returns = 0;
  /// λ_min is bracketed to eigen_tolerance·η instead of min_eigen's float floor (0). Every test
  /// here compares against η, so 1e-3 (adaptive's choice) moves a decision only when a number
  /// lies within 1e-3·η of its threshold; the fits then start from that bracket's lower end.
  T eigen_tolerance = 0;
};

template <class T>
struct ModelDecision {
  SceneModel model = SceneModel::no_signal;
  int returns = 0;                       ///< K: 1 for single_return, K for sparse, 0 otherwise
  PixelStatus status = PixelStatus::ok;  ///< no_signal, invalid_measurement (λ_min < −η), ok …
  // Evidence (units of b unless noted):
  T b0 = 0;
  T lambda_min = 0;   ///< λ_min(B): uniform strength; < 0 ⇒ indefinite (Prop. 1)
  T noise_floor = 0;  ///< η
  /// ρ_k, k = 0..m: Rayleigh excess of the order-k kernel candidate above λ_min's lower bound.
  std::array<T, kMaxSize> section_excess{};
  int candidate_order = 0;  ///< smallest k ≥ 1 with ρ_k ≤ η
  int tested_order = 0;     ///< last order whose fit was tested (0: none)
  /// max_returns cut the decision short: no k ≤ K_max has ρ_k ≤ η (the bracket proves it), so
  /// no fit was tested. lambda_min / kernel_shift / section_excess are then the bracket's at the
  /// stop (λ_min within [kernel_shift, kernel_shift + 2(lambda_min − kernel_shift)]), not
  /// converged.
  bool beyond_max_returns = false;
  T fit_residual2 = 0;   ///< ‖b_{1..m} − Σ w s‖² of the tested fit
  T fit_threshold2 = 0;  ///< its acceptance threshold
  T uniform = 0;         ///< uniform part of the accepted sparse fit (b0 − Σ w), else λ_min
  /// PD shift of the eigen solve (MinEigen::lower): with lambda_min it lets a caller run
  /// pisarenko_fit(b, lambda_min, kernel_shift, returns) without a second eigen solve.
  T kernel_shift = 0;
  /// The accepted K-return fit (free uniform) when the decision came from step 4 (K < m);
  /// count = 0 otherwise. Phases [rad] and weights are ready for the range stage.
  PisarenkoResult<T> fit{};
};

/// Decide the model for one pixel's moments b[0..m] (m = 1..kMaxOrder).
template <class T>
ModelDecision<T> select_model(std::span<const Complex<T>> b,
                              const ModelSelectionOptions<T>& options) noexcept;

}  // namespace tofpipe::core
