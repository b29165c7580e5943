// Hermitian Toeplitz machinery: Levinson–Durbin, Proposition 1, smallest eigenpair
// (Cybenko & Van Loan 1986), biasing and b0 estimation (seed 000, Sec. 3.3, 4.3, 5.1).
// docs/conventions.md derives the formulas used here.
#include "tofpipe/core/toeplitz.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "min_eigen_bracket.hpp"

namespace tofpipe::core {
namespace {

template <class T>
bool all_finite(std::span<const Complex<T>> b) noexcept {
  for (const auto& v : b) {
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) return false;
  }
  return true;
}

/// |b0| + 2 Σ_{j≥1} |b_j|: Gershgorin bound of ‖B‖₂ (every row sum of |B| is at most this).
/// a·b and a·conj(b) written out: GCC's std::complex multiplication checks its result for NaN and
/// calls __mulsc3/__muldc3 (C99 Annex G inf recovery), which blocks unrolling of the O(m²) loops.
/// Inputs here are finite (checked on entry) and the recursion stops at the first non-finite or
/// non-positive prediction error, so the recovery path can never matter.
template <class T>
Complex<T> multiply(Complex<T> a, Complex<T> b) noexcept {
  return Complex<T>(a.real() * b.real() - a.imag() * b.imag(),
                    a.real() * b.imag() + a.imag() * b.real());
}
template <class T>
Complex<T> multiply_conj(Complex<T> a, Complex<T> b) noexcept {
  return Complex<T>(a.real() * b.real() + a.imag() * b.imag(),
                    a.imag() * b.real() - a.real() * b.imag());
}

template <class T>
T toeplitz_scale(std::span<const Complex<T>> b) noexcept {
  T s = std::abs(b[0].real());
  for (std::size_t j = 1; j < b.size(); ++j) s += T(2) * std::abs(b[j]);
  return s;
}

}  // namespace

template <class T>
Levinson<T> levinson_shifted(std::span<const Complex<T>> b, T shift) noexcept {
  Levinson<T> out;
  const int n = static_cast<int>(b.size());
  out.predictor[0] = Complex<T>(1);
  out.predictor_norm2[0] = T(1);
  if (n < 1 || n > kMaxSize || !all_finite(b) || !std::isfinite(shift)) {
    out.failed_at = 0;
    return out;
  }
  const int m = n - 1;
  out.m = m;
  T error = b[0].real() - shift;
  out.prediction_error[0] = error;
  if (!(error > T(0))) {
    out.failed_at = 0;
    return out;
  }
  auto& a = out.predictor;
  for (int k = 1; k <= m; ++k) {
    // Δ_k = Σ_{l=0}^{k-1} b_{k-l} a_l: row k of B_{k+1} applied to [a; 0]. b0 never enters.
    Complex<T> delta = b[k];
    for (int l = 1; l < k; ++l) delta += multiply(b[k - l], a[l]);
    const T minus_inverse = T(-1) / error;
    const Complex<T> kappa(delta.real() * minus_inverse, delta.imag() * minus_inverse);
    out.reflection[k - 1] = kappa;
    // a ← [a; 0] + κ [0; J conj(a)], in place from both ends.
    a[k] = Complex<T>(0);
    for (int l = 0, r = k; l <= r; ++l, --r) {
      const Complex<T> al = a[l];
      const Complex<T> ar = a[r];
      a[l] = al + multiply_conj(kappa, ar);
      if (l != r) a[r] = ar + multiply_conj(kappa, al);
    }
    error *= T(1) - std::norm(kappa);
    out.prediction_error[k] = error;
    T norm2 = 0;
    for (int l = 0; l <= k; ++l) norm2 += std::norm(a[l]);
    out.predictor_norm2[k] = norm2;
    if (!(error > T(0)) || !std::isfinite(error)) {
      out.failed_at = k;
      return out;
    }
  }
  out.positive_definite = true;
  const T inv_error = T(1) / error;
  for (int l = 0; l <= m; ++l) out.q[l] = a[l] * inv_error;
  return out;
}

template <class T>
Levinson<T> levinson(std::span<const Complex<T>> b) noexcept {
  return levinson_shifted<T>(b, T(0));
}

template <class T>
bool is_positive_definite(std::span<const Complex<T>> b) noexcept {
  return levinson<T>(b).positive_definite;
}

template <class T>
MinEigen<T> min_eigen(std::span<const Complex<T>> b, T relative_degeneracy_tolerance) noexcept {
  MinEigen<T> r;
  r.vector[0] = Complex<T>(1);
  const int n = static_cast<int>(b.size());
  if (n < 1 || n > kMaxSize || !all_finite(b)) return r;  // converged = false, λ = 0
  const int m = n - 1;
  const T scale = toeplitz_scale(b);
  r.scale = scale;
  if (!(scale > T(0)) || !std::isfinite(scale)) {
    // B = 0: every vector is an eigenvector of λ = 0; the recursion degenerates at order 0.
    r.converged = std::isfinite(scale);
    r.order = 0;
    r.multiplicity_hint = m + 1;
    return r;
  }
  const detail::EigenBracket<T> bracket = detail::min_eigen_bracket<T>(
      b, scale, [](const Levinson<T>&, T, T) noexcept { return false; });
  if (!bracket.valid) return r;  // cannot happen for finite input; stay bounded
  detail::fill_from_bracket(bracket, m, scale, r);
  const T lo = bracket.lo;
  const T hi = bracket.hi;
  const Levinson<T>& at_lo = bracket.at_lo;

  // Order detection (repeated λ_min): the first order whose zero-padded predictor is already a
  // kernel vector of B − λI up to the tolerance.
  const T degeneracy = std::max(relative_degeneracy_tolerance * scale, hi - lo);
  int order = m;
  for (int k = 0; k <= m; ++k) {
    if (r.section_excess[k] <= degeneracy) {
      order = k;
      break;
    }
  }
  r.order = order;
  r.multiplicity_hint = m + 1 - order;
  const Levinson<T> kernel = (order == m) ? at_lo : levinson_shifted<T>(b.first(order + 1), lo);
  const T norm = std::sqrt(kernel.predictor_norm2[order]);
  for (int l = 0; l <= order; ++l) r.vector[l] = kernel.predictor[l] / norm;
  for (int l = order + 1; l <= m; ++l) r.vector[l] = Complex<T>(0);
  return r;
}

template <class T>
MinEigen<T> min_eigen(std::span<const Complex<T>> b) noexcept {
  return min_eigen<T>(b, default_degeneracy_tolerance<T>());
}

template <class T>
T min_eigen_zero_diagonal(std::span<const Complex<T>> b) noexcept {
  if (b.empty() || b.size() > static_cast<std::size_t>(kMaxSize)) return T(0);
  std::array<Complex<T>, kMaxSize> zero_diagonal{};
  std::copy(b.begin(), b.end(), zero_diagonal.begin());
  zero_diagonal[0] = Complex<T>(0);
  const auto eig = min_eigen<T>(std::span<const Complex<T>>(zero_diagonal.data(), b.size()));
  // Trace 0 ⇒ λ_min ≤ 0; clamp the rounding so that ε − λ_min ≥ ε always holds.
  return std::min(eig.lambda, T(0));
}

template <class T>
BiasResult<T> bias(std::span<Complex<T>> b, T relative_epsilon, BiasMode mode) noexcept {
  BiasResult<T> result;
  if (b.empty() || b.size() > static_cast<std::size_t>(kMaxSize)) return result;
  const std::span<const Complex<T>> cb(b.data(), b.size());
  if (!all_finite(cb) || !std::isfinite(relative_epsilon)) return result;
  // B = b0·I + A₀ with A₀ the zero-diagonal part, hence λ_min(B) = b0 + λ_min(A₀) exactly and
  // λ_min(b0·I + s·A₀) = b0 + s·λ_min(A₀) for s ≥ 0. One eigen solve covers both modes.
  const T lambda_zero_diagonal = min_eigen_zero_diagonal<T>(cb);
  const T b0 = b[0].real();
  const T lambda_before = b0 + lambda_zero_diagonal;
  result.lambda_min_before = lambda_before;
  result.lambda_min_after = lambda_before;
  // ε relative to the measured b0; without a positive b0 fall back to the harmonics' scale
  // −λ_min(A₀) (the estimate_b0 rule).
  const T epsilon = b0 > T(0) ? relative_epsilon * b0 : relative_epsilon * (-lambda_zero_diagonal);
  if (!(lambda_before < epsilon)) return result;
  result.changed = true;
  if (mode == BiasMode::scale_harmonics && b0 > epsilon && lambda_zero_diagonal < T(0)) {
    const T s = std::clamp((b0 - epsilon) / (-lambda_zero_diagonal), T(0), T(1));
    for (std::size_t j = 1; j < b.size(); ++j) b[j] *= s;
    result.scale = s;
    result.lambda_min_after = b0 + s * lambda_zero_diagonal;
    return result;
  }
  // raise_b0 (also the fallback when scaling cannot reach ε, i.e. b0 ≤ ε).
  b[0] = Complex<T>(epsilon - lambda_zero_diagonal, T(0));
  result.lambda_min_after = epsilon;
  return result;
}

template <class T>
T estimate_b0(std::span<Complex<T>> b, T relative_epsilon) noexcept {
  if (b.empty() || b.size() > static_cast<std::size_t>(kMaxSize)) return T(0);
  const std::span<const Complex<T>> cb(b.data(), b.size());
  if (!all_finite(cb) || !std::isfinite(relative_epsilon)) return T(0);
  // ε = relative_epsilon · (−λ_min(A₀)): the uniform part is a fixed fraction of the harmonics'
  // own scale, so the estimate is invariant under scaling of the measurement.
  const T lambda_zero_diagonal = min_eigen_zero_diagonal<T>(cb);
  const T b0 = (T(1) + relative_epsilon) * (-lambda_zero_diagonal);
  b[0] = Complex<T>(b0, T(0));
  return b0;
}

#define TOFPIPE_INSTANTIATE_TOEPLITZ(T)                                              \
  template Levinson<T> levinson<T>(std::span<const Complex<T>>) noexcept;            \
  template Levinson<T> levinson_shifted<T>(std::span<const Complex<T>>, T) noexcept; \
  template bool is_positive_definite<T>(std::span<const Complex<T>>) noexcept;       \
  template MinEigen<T> min_eigen<T>(std::span<const Complex<T>>) noexcept;           \
  template MinEigen<T> min_eigen<T>(std::span<const Complex<T>>, T) noexcept;        \
  template T min_eigen_zero_diagonal<T>(std::span<const Complex<T>>) noexcept;       \
  template BiasResult<T> bias<T>(std::span<Complex<T>>, T, BiasMode) noexcept;       \
  template T estimate_b0<T>(std::span<Complex<T>>, T) noexcept;

TOFPIPE_INSTANTIATE_TOEPLITZ(float)
TOFPIPE_INSTANTIATE_TOEPLITZ(double)

#undef TOFPIPE_INSTANTIATE_TOEPLITZ

}  // namespace tofpipe::core
