// Per-pixel model selection from the Toeplitz spectrum (see model_selection.hpp and
// docs/conventions.md, "Model selection").
#include "tofpipe/core/model_selection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

namespace {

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

  const MinEigen<T> eig = min_eigen<T>(b);
  const T eta = options.noise_factor * sigma * std::sqrt(T(2 * m + 1));
  d.lambda_min = eig.lambda;
  d.noise_floor = eta;
  d.section_excess = eig.section_excess;
  d.uniform = eig.lambda;
  d.kernel_shift = eig.lower;
  if (eig.lambda < -eta) {
    d.status = PixelStatus::invalid_measurement;  // indefinite beyond noise (Prop. 1)
  } else if (!eig.converged) {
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
  PisarenkoOptions<T> fit_options;
  fit_options.free_uniform = true;  // λ_min is biased by noise; the uniform part is free
  for (int order = candidate; order <= std::min(candidate + 1, m - 1); ++order) {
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
