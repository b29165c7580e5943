// Per-pixel model selection from the Toeplitz spectrum (see model_selection.hpp and
// docs/conventions.md, "Model selection").
#include "tofpipe/core/model_selection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "min_eigen_bracket.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

namespace {

/// λ_min bracket of B for a decision with a tolerance or capped at K_max = cap < m returns: the
/// min_eigen iteration, stopped when the bracket is `width` narrow (0: run to min_eigen's floor),
/// or, with a cap, once it proves that no order k ≤ cap has ρ_k ≤ η at the converged lower end
/// (the only use model selection makes of more precision) and the λ_min < −η question is settled.
/// Why the stop is exact: ρ_k(x) = E_k(x)/‖a_k(x)‖² = E_k/(−E_k') with E_k concave, so
/// dρ_k/dx = −1 + E_k E_k''/E_k'² ≤ −1 wherever E_k > 0. The converged lower end x* lies in every
/// bracket [lo, hi], so ρ_k(x*) ≥ ρ_k(hi) + (hi − x*) ≥ ρ_k(hi) once the order-k recursion is
/// positive at hi. A ρ_k(lo) ≤ η, conversely, stays ≤ η (ρ_k only falls as lo rises): the pixel
/// will be fitted and the bracket runs on, to `width` or (width 0) to min_eigen's floor with
/// min_eigen's numbers.
template <class T>
MinEigen<T> bracketed_min_eigen(std::span<const Complex<T>> b, T eta, int cap, T width,
                                bool& stopped) noexcept {
  MinEigen<T> r;
  const int m = static_cast<int>(b.size()) - 1;
  T scale = std::abs(b[0].real());  // toeplitz.cpp's scale, bit for bit
  for (int j = 1; j <= m; ++j) scale += T(2) * std::abs(b[j]);
  r.scale = scale;
  // ρ_k(hi) is a float evaluation: ask for a margin of the recursion's rounding (≈ k ulps of
  // the scale per order) before calling it above η.
  constexpr T eps = std::numeric_limits<T>::epsilon();
  const T threshold = eta + T(64) * T(m + 1) * eps * scale;
  bool fit_certain = false;
  auto settled = [&](const Levinson<T>& at_lo, T lo, T hi) noexcept {
    if (hi - lo <= width) return true;
    if (cap >= m || fit_certain || !(lo >= -eta || hi < -eta)) return false;
    for (int k = 1; k <= cap; ++k) {
      if (!(at_lo.prediction_error[k] / at_lo.predictor_norm2[k] > eta)) {
        fit_certain = true;
        return false;
      }
    }
    const Levinson<T> at_hi = levinson_shifted<T>(b.first(cap + 1), hi);
    if (!at_hi.positive_definite) return false;
    for (int k = 1; k <= cap; ++k) {
      if (!(at_hi.prediction_error[k] / at_hi.predictor_norm2[k] > threshold)) return false;
    }
    return true;
  };
  const detail::EigenBracket<T> bracket = detail::min_eigen_bracket<T>(b, scale, settled);
  if (!bracket.valid) return r;
  detail::fill_from_bracket(bracket, m, scale, r);
  stopped = bracket.stopped;
  return r;
}

/// The decision on moments normalised to scale = |b0| + 2Σ|b_j| = 1 (σ normalised alike), so
/// that squares of float moments of any magnitude stay finite.
template <class T>
ModelDecision<T> decide_normalised(std::span<const Complex<T>> b,
                                   const ModelSelectionOptions<T>& options) noexcept {
  ModelDecision<T> d;
  const int n = static_cast<int>(b.size());
  if (n < 2 || n > kMaxSize) {
    d.status = PixelStatus::bad_parameter;
    return d;
  }
  T scale = 0;
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(b[j].real()) || !std::isfinite(b[j].imag())) {
      d.status = PixelStatus::invalid_measurement;
      return d;
    }
    scale += (j == 0 ? T(1) : T(2)) * std::abs(b[j]);
  }
  const int m = n - 1;
  const T b0 = b[0].real();
  d.b0 = b0;
  // Noise-free callers still get a floor: the rounding of T relative to ‖B‖.
  constexpr T eps = std::numeric_limits<T>::epsilon();
  const T given = std::isfinite(options.noise_sigma) ? std::abs(options.noise_sigma) : T(0);
  const T sigma = std::max(given, T(100) * eps * scale);
  if (!(b0 > options.no_signal_factor * sigma)) {
    d.status = PixelStatus::no_signal;
    return d;
  }

  const T eta = options.noise_factor * sigma * std::sqrt(T(2 * m + 1));
  const int cap = (options.max_returns >= 1 && options.max_returns < m) ? options.max_returns : m;
  bool stopped = false;
  const T width = std::isfinite(options.eigen_tolerance) && options.eigen_tolerance > T(0)
                      ? options.eigen_tolerance * eta
                      : T(0);
  const MinEigen<T> eig = (cap < m || width > T(0))
                              ? bracketed_min_eigen<T>(b, eta, cap, width, stopped)
                              : min_eigen<T>(b);
  d.lambda_min = eig.lambda;
  d.noise_floor = eta;
  d.section_excess = eig.section_excess;
  d.uniform = eig.lambda;
  d.kernel_shift = eig.lower;
  if (eig.lambda < -eta) {
    d.status = PixelStatus::invalid_measurement;  // indefinite beyond noise (Prop. 1)
  } else if (!eig.converged && !stopped) {
    d.status = PixelStatus::numerical_failure;
  }
  if (b0 - eig.lambda <= eta) {
    // All light is uniform within noise: no return stands out; the density is flat.
    d.model = SceneModel::diffuse;
    return d;
  }

  // Smallest order whose section is already degenerate within noise: k returns (+ uniform)
  // explain the first k harmonics. Confirm on all m harmonics by the fit residual.
  int candidate = m;
  for (int k = 1; k <= m; ++k) {
    if (eig.section_excess[k] <= eta) {
      candidate = k;
      break;
    }
  }
  d.candidate_order = candidate;
  if (candidate > cap) {
    // No fit of ≤ K_max returns can be tested: the capped decision (stopped early or not).
    d.model = SceneModel::diffuse;
    d.beyond_max_returns = true;
    return d;
  }
  PisarenkoOptions<T> fit_options;
  fit_options.free_uniform = true;  // λ_min is biased by noise; the uniform part is free
  for (int order = candidate; order <= std::min({candidate + 1, m - 1, cap}); ++order) {
    const PisarenkoResult<T> fit = pisarenko_fit<T>(b, eig.lambda, eig.lower, order, fit_options);
    const T dof = T(2 * (m - order));
    const T threshold = T(0.5) * sigma * sigma * (dof + options.fit_sigmas * std::sqrt(T(2) * dof));
    d.tested_order = order;
    d.fit_residual2 = fit.residual_norm2;
    d.fit_threshold2 = threshold;
    if (fit.count >= 1 && fit.status != PixelStatus::numerical_failure &&
        fit.residual_norm2 <= threshold) {
      d.returns = fit.count;
      d.model = fit.count == 1 ? SceneModel::single_return : SceneModel::sparse;
      d.uniform = fit.uniform_lambda;
      d.fit = fit;
      return d;
    }
  }
  // m returns always reproduce the moments exactly (Thm. 2 applied to B − λ_min I); they are
  // evidence of sparsity only when B is on the PSD boundary (no uniform part beyond noise).
  if (eig.lambda <= eta) {
    d.returns = m;
    d.model = m == 1 ? SceneModel::single_return : SceneModel::sparse;
    return d;
  }
  d.model = SceneModel::diffuse;
  return d;
}

}  // namespace

template <class T>
ModelDecision<T> select_model(std::span<const Complex<T>> b,
                              const ModelSelectionOptions<T>& options) noexcept {
  const std::size_t n = b.size();
  if (n < 2 || n > static_cast<std::size_t>(kMaxSize)) return decide_normalised<T>(b, options);
  T scale = 0;
  for (std::size_t j = 0; j < n; ++j) scale += (j == 0 ? T(1) : T(2)) * std::abs(b[j]);
  if (!(scale > T(0)) || !std::isfinite(scale)) return decide_normalised<T>(b, options);
  std::array<Complex<T>, kMaxSize> normalised{};
  for (std::size_t j = 0; j < n; ++j) normalised[j] = b[j] / scale;
  ModelSelectionOptions<T> scaled = options;
  scaled.noise_sigma = options.noise_sigma / scale;
  ModelDecision<T> d =
      decide_normalised<T>(std::span<const Complex<T>>(normalised.data(), n), scaled);
  constexpr T kMax = std::numeric_limits<T>::max();
  d.b0 = b[0].real();
  d.lambda_min *= scale;
  d.noise_floor *= scale;
  d.uniform *= scale;
  d.kernel_shift *= scale;
  for (int k = 0; k < d.fit.count; ++k) d.fit.weight[k] *= scale;
  d.fit.uniform_lambda *= scale;
  d.fit.uniform_density *= scale;
  d.fit.residual_norm2 = std::min(d.fit.residual_norm2 * scale * scale, kMax);
  d.fit.scale *= scale;
  for (auto& rho : d.section_excess) rho *= scale;
  d.fit_residual2 = std::min(d.fit_residual2 * scale * scale, kMax);
  d.fit_threshold2 = std::min(d.fit_threshold2 * scale * scale, kMax);
  return d;
}

template ModelDecision<float> select_model<float>(std::span<const Complex<float>>,
                                                  const ModelSelectionOptions<float>&) noexcept;
template ModelDecision<double> select_model<double>(std::span<const Complex<double>>,
                                                    const ModelSelectionOptions<double>&) noexcept;

}  // namespace tofpipe::core
