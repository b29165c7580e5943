// Pisarenko estimate (seed 000, Theorem 2 and Sec. 5.1): split the moments into a uniform part of
// strength λ_min(B) and at most m Dirac returns, b_j − λ_min δ_{j0} = Σ_k w_k e^{i j φ_k} (Eq. 4).
// Phases are the roots of c*·s(φ) for a kernel vector c of B − λ_min I, z = e^{iφ}; weights solve
// Eq. 4 in least squares. O(m²) per eigen iteration plus a degree-K root solve; noexcept,
// allocation-free; instantiated for float (hot path) and double (reference).
#pragma once

#include <array>
#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

template <class T>
struct PisarenkoOptions {
  /// Relative (× MinEigen::scale) section excess below which the recursion counts as
  /// degenerate at order K < m: fewer returns than m, repeated λ_min. Sets the resolution.
  T degeneracy_tolerance = default_degeneracy_tolerance<T>();
  /// Returns with w < min_relative_weight · (b0 − λ_min) are dropped (negligible).
  T min_relative_weight = sizeof(T) >= 8 ? T(1e-9) : T(1e-5);
  /// Returns closer than this [rad] are merged into one (weighted circular mean); flagged.
  T merge_distance = sizeof(T) >= 8 ? T(1e-7) : T(1e-3);
  /// λ_min < −validity_tolerance · scale ⇒ B indefinite ⇒ invalid_measurement (Prop. 1).
  T validity_tolerance = sizeof(T) >= 8 ? T(1e-12) : T(1e-6);
  /// b0 ≤ no_signal_level (absolute, units of b) ⇒ no_signal.
  T no_signal_level = T(0);
  /// A section excess above rounding but below degeneracy_tolerance means close returns were
  /// merged by the order choice; flag merged_returns when it exceeds this (× scale).
  T merge_evidence = sizeof(T) >= 8 ? T(1e-13) : T(1e-6);
  /// Gauss–Newton polishing steps of (φ_k, w_k) against Eq. 4 after the root solve (0 = off).
  int refine_iterations = 3;
  /// Fit Eq. 4 over j = 1..m only and report uniform = b0 − Σ w_k (the uniform part is a free
  /// parameter instead of λ_min). Used by model selection, where λ_min is biased by noise.
  bool free_uniform = false;
};

template <class T>
struct PisarenkoResult {
  int count = 0;                      ///< K returns reported (after dropping / merging)
  std::array<T, kMaxOrder> phase{};   ///< φ_k [rad] in [0, 2π), ascending
  std::array<T, kMaxOrder> weight{};  ///< w_k ≥ 0 (units of b), Eq. 4
  T uniform_lambda = 0;               ///< λ_min(B) = 2π · uniform density (units of b)
  T uniform_density = 0;              ///< λ_min / (2π) [units of b per rad]
  PixelStatus status = PixelStatus::ok;
  // Evidence: the numbers the result rests on.
  int order = 0;         ///< degree of the kernel polynomial (order where recursion degenerated)
  int multiplicity = 1;  ///< multiplicity of λ_min (m + 1 − order)
  int dropped = 0;       ///< roots dropped for negligible (or negative) weight
  int merged = 0;        ///< roots merged for being closer than merge_distance
  T max_radius_deviation = 0;  ///< max | |z_k| − 1 | of the roots (0 for exact data)
  T residual = 0;  ///< ‖b' − Σ w_k s(φ_k)‖ / ‖b'‖, b' = b − λ_min e₀ (Eq. 4 fit)
  T residual_norm2 = 0;  ///< ‖b' − Σ w_k s(φ_k)‖² (absolute, units of b²)
  T section_excess = 0;  ///< MinEigen::section_excess[order] / scale
  T scale = 0;           ///< MinEigen::scale
  bool eigen_converged = false;
  bool roots_converged = false;
};

/// Full Pisarenko estimate: λ_min, model order K from the data, phases, weights.
/// Status: no_signal (b0 ≤ no_signal_level), invalid_measurement (λ_min < −tol, the sparse part
/// is still returned for B − λ_min I), merged_returns, numerical_failure (eigen/roots did not
/// converge; bounded output), bad_parameter (b.size() ∉ [2, kMaxSize]), ok.
template <class T>
PisarenkoResult<T> pisarenko(std::span<const Complex<T>> b,
                             const PisarenkoOptions<T>& options = {}) noexcept;

/// Fit `order` returns given the uniform strength `lambda` (≤ λ_min(B), the caller's choice) and
/// the PD shift `kernel_shift` at which the order-`order` predictor of B − shift·I is taken as the
/// kernel vector. Used by pisarenko() and by model selection to test a lower order.
template <class T>
PisarenkoResult<T> pisarenko_fit(std::span<const Complex<T>> b, T lambda, T kernel_shift, int order,
                                 const PisarenkoOptions<T>& options = {}) noexcept;

}  // namespace tofpipe::core
