// Sharp bounds on the Poisson-smoothed density (seed 000, Sec. 5.2); derivation in the header.
#include "tofpipe/core/error_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tofpipe::core {

template <class T>
T poisson_kernel(T r, T phase_rad) noexcept {
  // |1 − r e^{iφ}|² = 1 − 2 r cos φ + r².
  return (T(1) - r * r) / (T(kTwoPi) * (T(1) - T(2) * r * std::cos(phase_rad) + r * r));
}

namespace {

template <class T>
SmoothedBounds<T> trivial_bounds(T b0, T r) noexcept {
  if (!(b0 > 0) || !(r > 0 && r < 1)) return {T(0), T(0)};
  // P_r ranges over [(1 − r)/(2π(1 + r)), (1 + r)/(2π(1 − r))]; any mass b₀ stays in between.
  return {b0 * (T(1) - r) / (T(kTwoPi) * (T(1) + r)), b0 * (T(1) + r) / (T(kTwoPi) * (T(1) - r))};
}

/// Forward substitution y = L⁻¹ x (L lower triangular, row-major n×n).
template <class T>
void forward_solve(const SmoothedBoundsModel<T>& model, const std::array<Complex<T>, kMaxSize>& x,
                   std::array<Complex<T>, kMaxSize>& y) noexcept {
  const int n = model.m + 1;
  for (int i = 0; i < n; ++i) {
    Complex<T> s = x[i];
    for (int k = 0; k < i; ++k) s -= model.cholesky[i * kMaxSize + k] * y[k];
    y[i] = s / model.cholesky[i * kMaxSize + i].real();
  }
}

}  // namespace

template <class T>
SmoothedBoundsModel<T> smoothed_bounds_prepare(std::span<const Complex<T>> b, T r) noexcept {
  SmoothedBoundsModel<T> model;
  const int m = static_cast<int>(b.size()) - 1;
  model.r = r;
  if (m < 1 || m > kMaxOrder || !(r > 0 && r < 1)) return model;  // bad_parameter
  model.m = m;
  for (const auto& x : b)
    if (!std::isfinite(x.real()) || !std::isfinite(x.imag())) {
      model.status = PixelStatus::no_signal;
      return model;
    }
  model.b0 = b[0].real();
  if (!(model.b0 > 0)) {
    model.status = PixelStatus::no_signal;
    return model;
  }
  // The bounds are homogeneous of degree 1 in b: factor b/b₀ (unit mass) and scale the bounds
  // back, so that α, γ and ρ² (products of order b₀²) stay in range for any b₀.
  const T inv_b0 = T(1) / model.b0;
  for (int j = 1; j <= m; ++j) model.b[j] = b[j] * inv_b0;
  model.b[0] = Complex<T>(1, 0);
  // T_{jk} = b_{k−j}: b_{k−j} for k ≥ j, conj(b_{j−k}) below the diagonal. Cholesky T = L L*.
  auto entry = [&](int j, int k) { return k >= j ? model.b[k - j] : std::conj(model.b[j - k]); };
  const int n = m + 1;
  for (int j = 0; j < n; ++j) {
    T diag = entry(j, j).real();
    for (int k = 0; k < j; ++k) diag -= std::norm(model.cholesky[j * kMaxSize + k]);
    // Relative floor: a pivot at rounding level means B is singular to working precision.
    if (!(diag > T(64) * std::numeric_limits<T>::epsilon())) {
      model.status = PixelStatus::invalid_measurement;
      return model;
    }
    const T l = std::sqrt(diag);
    model.cholesky[j * kMaxSize + j] = Complex<T>(l, 0);
    for (int i = j + 1; i < n; ++i) {
      Complex<T> s = entry(i, j);
      for (int k = 0; k < j; ++k)
        s -= model.cholesky[i * kMaxSize + k] * std::conj(model.cholesky[j * kMaxSize + k]);
      model.cholesky[i * kMaxSize + j] = s / l;
    }
  }
  model.status = PixelStatus::ok;
  return model;
}

template <class T>
SmoothedBounds<T> smoothed_bounds(const SmoothedBoundsModel<T>& model, T theta_rad) noexcept {
  const SmoothedBounds<T> trivial = trivial_bounds(model.b0, model.r);
  if (model.status != PixelStatus::ok) return trivial;
  const int m = model.m;
  const T r = model.r;
  const Complex<T> c(r * std::cos(theta_rad), -r * std::sin(theta_rad));
  // a_j = Σ_{n<j} c^n b_{n−j} + c^j b₀/2,  v_j = c^j / 2.
  std::array<Complex<T>, kMaxSize> a{};
  std::array<Complex<T>, kMaxSize> v{};
  std::array<Complex<T>, kMaxSize> power{};
  power[0] = Complex<T>(1, 0);
  for (int j = 1; j <= m; ++j) power[j] = power[j - 1] * c;
  for (int j = 0; j <= m; ++j) {
    Complex<T> s = power[j] * T(0.5);  // unit mass (prepare)
    for (int n = 0; n < j; ++n) s += power[n] * std::conj(model.b[j - n]);
    a[j] = s;
    v[j] = power[j] * T(0.5);
  }
  std::array<Complex<T>, kMaxSize> la{};
  std::array<Complex<T>, kMaxSize> lv{};
  forward_solve(model, a, la);
  forward_solve(model, v, lv);
  T alpha = 0;
  T gamma = 0;
  Complex<T> beta(0);
  for (int j = 0; j <= m; ++j) {
    alpha += std::norm(la[j]);
    gamma += std::norm(lv[j]);
    beta += std::conj(lv[j]) * la[j];
  }
  const T kappa = T(1) / (T(2) * (T(1) - r * r));
  const Complex<T> offset = Complex<T>(kappa, 0) - beta;
  const Complex<T> centre = offset / gamma;
  const T radius_sq = (std::norm(offset) - alpha * gamma) / (gamma * gamma);
  const T radius = std::sqrt(std::max(radius_sq, T(0)));  // rounding can make ρ² slightly < 0
  const T scale = model.b0 / T(kTwoPi);
  SmoothedBounds<T> out{(centre.real() - radius) * scale, (centre.real() + radius) * scale};
  // The trivial bounds hold for every h; clamping keeps rounding (or NaN from a degenerate γ) out.
  if (!std::isfinite(out.lower) || !std::isfinite(out.upper)) return trivial;
  out.lower = std::clamp(out.lower, trivial.lower, trivial.upper);
  out.upper = std::clamp(out.upper, out.lower, trivial.upper);
  return out;
}

template <class T>
bool smoothed_bounds_frame(const SmoothedBoundsModel<T>& model, std::span<T> lower,
                           std::span<T> upper) noexcept {
  const std::size_t n = lower.size();
  if (n == 0 || upper.size() != n) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const auto bounds = smoothed_bounds(model, static_cast<T>(kTwoPi * static_cast<double>(i) / n));
    lower[i] = bounds.lower;
    upper[i] = bounds.upper;
  }
  return true;
}

template float poisson_kernel<float>(float, float) noexcept;
template double poisson_kernel<double>(double, double) noexcept;
template SmoothedBoundsModel<float> smoothed_bounds_prepare<float>(std::span<const Complex<float>>,
                                                                   float) noexcept;
template SmoothedBoundsModel<double> smoothed_bounds_prepare<double>(
    std::span<const Complex<double>>, double) noexcept;
template SmoothedBounds<float> smoothed_bounds<float>(const SmoothedBoundsModel<float>&,
                                                      float) noexcept;
template SmoothedBounds<double> smoothed_bounds<double>(const SmoothedBoundsModel<double>&,
                                                        double) noexcept;
template bool smoothed_bounds_frame<float>(const SmoothedBoundsModel<float>&, std::span<float>,
                                           std::span<float>) noexcept;
template bool smoothed_bounds_frame<double>(const SmoothedBoundsModel<double>&, std::span<double>,
                                            std::span<double>) noexcept;

}  // namespace tofpipe::core
