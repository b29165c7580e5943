// Pisarenko estimate (seed 000, Theorem 2, Eq. 4, Sec. 5.1). See docs/conventions.md.
#include "tofpipe/core/pisarenko.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tofpipe/core/polynomial.hpp"

namespace tofpipe::core {
namespace {

constexpr int kMaxRows = 2 * kMaxSize;   // Re and Im of b_0..b_m
constexpr int kMaxCols = 2 * kMaxOrder;  // phases and weights (Gauss–Newton refinement)

template <class T>
using Matrix = std::array<std::array<T, kMaxCols>, kMaxRows>;
template <class T>
using ColumnVector = std::array<T, kMaxCols>;

/// Linear least squares min ‖A x − y‖₂ (rows × cols, real) by Householder QR. Columns whose
/// diagonal of R falls below `rank_tolerance` · max diagonal are numerically dependent (returns
/// closer than the data resolve): they get x = 0 and are reported in `dependent`.
template <class T>
void least_squares(Matrix<T>& a, std::array<T, kMaxRows>& y, int rows, int cols, T rank_tolerance,
                   ColumnVector<T>& x, std::array<bool, kMaxCols>& dependent) noexcept {
  ColumnVector<T> diagonal{};
  for (int c = 0; c < cols; ++c) {
    T norm2 = 0;
    for (int r = c; r < rows; ++r) norm2 += a[r][c] * a[r][c];
    const T norm = std::sqrt(norm2);
    if (norm == T(0)) {
      diagonal[c] = 0;
      continue;
    }
    const T alpha = a[c][c] > T(0) ? -norm : norm;
    // v = a[c:, c] − alpha e_c, H = I − 2 v vᵀ / vᵀv.
    a[c][c] -= alpha;
    const T vtv = norm2 - T(2) * alpha * (a[c][c] + alpha) + alpha * alpha;
    if (vtv > T(0)) {
      for (int k = c + 1; k < cols; ++k) {
        T dot = 0;
        for (int r = c; r < rows; ++r) dot += a[r][c] * a[r][k];
        const T f = T(2) * dot / vtv;
        for (int r = c; r < rows; ++r) a[r][k] -= f * a[r][c];
      }
      T dot = 0;
      for (int r = c; r < rows; ++r) dot += a[r][c] * y[r];
      const T f = T(2) * dot / vtv;
      for (int r = c; r < rows; ++r) y[r] -= f * a[r][c];
    }
    diagonal[c] = alpha;
  }
  T largest = 0;
  for (int c = 0; c < cols; ++c) largest = std::max(largest, std::abs(diagonal[c]));
  for (int c = cols - 1; c >= 0; --c) {
    dependent[c] = !(std::abs(diagonal[c]) > rank_tolerance * largest);
    if (dependent[c]) {
      x[c] = 0;
      continue;
    }
    T s = y[c];
    for (int k = c + 1; k < cols; ++k) s -= a[c][k] * x[k];
    x[c] = s / diagonal[c];
  }
}

/// Insertion sort of the first `count` phases, weights following (count ≤ kMaxOrder).
template <class T>
void sort_by_phase(std::array<T, kMaxOrder>& phase, std::array<T, kMaxOrder>& weight,
                   int count) noexcept {
  count = std::min(count, kMaxOrder);
  for (int i = 1; i < count; ++i) {
    for (int k = i; k > 0 && phase[k] < phase[k - 1]; --k) {
      std::swap(phase[k], phase[k - 1]);
      std::swap(weight[k], weight[k - 1]);
    }
  }
}

template <class T>
T wrap_phase(T phase) noexcept {
  constexpr T two_pi = T(kTwoPi);
  if (!std::isfinite(phase)) return T(0);
  phase = std::fmod(phase, two_pi);
  if (phase < T(0)) phase += two_pi;
  if (phase >= two_pi) phase = T(0);  // rounding of −tiny + 2π
  return phase;
}

/// e^{i j φ_k} for j = 0..m, k < count, by repeated multiplication (error ~ j·eps, far cheaper
/// than (m+1)·count sin/cos pairs).
template <class T>
using Powers = std::array<std::array<Complex<T>, kMaxOrder>, kMaxSize>;

template <class T>
void unit_powers(const std::array<T, kMaxOrder>& phase, int count, int m, Powers<T>& e) noexcept {
  for (int k = 0; k < count; ++k) {
    const Complex<T> unit = std::polar(T(1), phase[k]);
    Complex<T> power(1);
    for (int j = 0; j <= m; ++j) {
      e[j][k] = power;
      power *= unit;
    }
  }
}

/// Weights of Eq. 4 for the given phases, least squares over all m+1 complex equations, with
/// b0 replaced by b0 − λ. Non-positive (or negligible) weights are removed and the rest re-solved
/// (a small active-set NNLS). Returns the number of phases kept (compacted in place).
template <class T>
int solve_weights(std::span<const Complex<T>> b, T b0_sparse, std::array<T, kMaxOrder>& phase,
                  std::array<T, kMaxOrder>& weight, int count, T min_weight, int first,
                  int& dropped) noexcept {
  const int m = static_cast<int>(b.size()) - 1;
  const int rows = 2 * (m + 1 - first);
  constexpr T eps = std::numeric_limits<T>::epsilon();
  for (int pass = 0; pass <= kMaxOrder && count > 0; ++pass) {
    Matrix<T> a;  // rows × count written below; least_squares reads no other entry
    std::array<T, kMaxRows> y{};
    Powers<T> e;
    unit_powers(phase, count, m, e);
    for (int j = first; j <= m; ++j) {
      const int row = 2 * (j - first);
      for (int k = 0; k < count; ++k) {
        a[row][k] = e[j][k].real();
        a[row + 1][k] = e[j][k].imag();
      }
      y[row] = j == 0 ? b0_sparse : b[j].real();
      y[row + 1] = j == 0 ? T(0) : b[j].imag();
    }
    std::array<bool, kMaxCols> dependent{};
    ColumnVector<T> solution{};
    least_squares(a, y, rows, count, T(64) * eps, solution, dependent);
    for (int k = 0; k < count; ++k) weight[k] = solution[k];
    int kept = 0;
    for (int k = 0; k < count; ++k) {
      if (!std::isfinite(weight[k]) || weight[k] <= min_weight || dependent[k]) continue;
      phase[kept] = phase[k];
      weight[kept] = weight[k];
      ++kept;
    }
    if (kept == count) return count;
    dropped += count - kept;
    count = kept;
  }
  return count;
}

/// ‖b' − Σ_k w_k s(φ_k)‖² over j = first..m (Eq. 4 with b0' = b0 − λ).
template <class T>
T residual_norm2(std::span<const Complex<T>> b, T b0_sparse, const std::array<T, kMaxOrder>& phase,
                 const std::array<T, kMaxOrder>& weight, int count, int first) noexcept {
  T r2 = 0;
  Powers<T> e;
  unit_powers(phase, count, static_cast<int>(b.size()) - 1, e);
  for (std::size_t j = static_cast<std::size_t>(first); j < b.size(); ++j) {
    Complex<T> model(0);
    for (int k = 0; k < count; ++k) model += weight[k] * e[j][k];
    const Complex<T> target = j == 0 ? Complex<T>(b0_sparse) : b[j];
    r2 += std::norm(target - model);
  }
  return r2;
}

/// Gauss–Newton on Eq. 4 in (φ_k, w_k) jointly, starting from the root/least-squares solution.
/// The kernel polynomial's roots are ill-conditioned for close returns; polishing against the
/// moments themselves restores full working accuracy. A step is kept only if it lowers the
/// residual and keeps every weight positive.
template <class T>
void refine(std::span<const Complex<T>> b, T b0_sparse, std::array<T, kMaxOrder>& phase,
            std::array<T, kMaxOrder>& weight, int count, int first, int iterations) noexcept {
  const int m = static_cast<int>(b.size()) - 1;
  const int rows = 2 * (m + 1 - first);
  constexpr T eps = std::numeric_limits<T>::epsilon();
  T current = residual_norm2(b, b0_sparse, phase, weight, count, first);
  for (int it = 0; it < iterations && count > 0; ++it) {
    if (!(current > T(0))) return;
    Matrix<T> jac;  // rows × 2·count written below; least_squares reads no other entry
    std::array<T, kMaxRows> r{};
    Powers<T> powers;
    unit_powers(phase, count, m, powers);
    for (int j = first; j <= m; ++j) {
      const int row = 2 * (j - first);
      Complex<T> model(0);
      for (int k = 0; k < count; ++k) {
        const Complex<T> e = powers[j][k];
        model += weight[k] * e;
        // ∂/∂φ_k (w_k e^{ijφ_k}) = i j w_k e^{ijφ_k};  ∂/∂w_k = e^{ijφ_k}.
        jac[row][k] = -T(j) * weight[k] * e.imag();
        jac[row + 1][k] = T(j) * weight[k] * e.real();
        jac[row][count + k] = e.real();
        jac[row + 1][count + k] = e.imag();
      }
      const Complex<T> target = j == 0 ? Complex<T>(b0_sparse) : b[j];
      r[row] = target.real() - model.real();
      r[row + 1] = target.imag() - model.imag();
    }
    ColumnVector<T> step{};
    std::array<bool, kMaxCols> dependent{};
    least_squares(jac, r, rows, 2 * count, T(64) * eps, step, dependent);
    std::array<T, kMaxOrder> new_phase = phase;
    std::array<T, kMaxOrder> new_weight = weight;
    for (int k = 0; k < count; ++k) {
      new_phase[k] = wrap_phase(phase[k] + step[k]);
      new_weight[k] = weight[k] + step[count + k];
      if (!(new_weight[k] > T(0))) return;
    }
    const T candidate = residual_norm2(b, b0_sparse, new_phase, new_weight, count, first);
    if (!(candidate < current)) return;
    phase = new_phase;
    weight = new_weight;
    current = candidate;
  }
}

}  // namespace

namespace {

/// Moments scaled to unit `scale` (|b0| + 2Σ|b_j|): squares of float moments of any magnitude
/// stay finite, and all tolerances become absolute. Returns the scale (0: all zero or bad).
template <class T>
T normalise(std::span<const Complex<T>> b, std::array<Complex<T>, kMaxSize>& out) noexcept {
  T scale = 0;
  for (std::size_t j = 0; j < b.size(); ++j) scale += (j == 0 ? T(1) : T(2)) * std::abs(b[j]);
  if (!(scale > T(0)) || !std::isfinite(scale)) return T(0);
  for (std::size_t j = 0; j < b.size(); ++j) out[j] = b[j] / scale;
  return scale;
}

/// Undo normalise() on a result: weights and uniform part scale with b, squares with b².
template <class T>
void rescale(PisarenkoResult<T>& r, T scale) noexcept {
  for (int k = 0; k < r.count; ++k) r.weight[k] *= scale;
  r.uniform_lambda *= scale;
  r.uniform_density *= scale;
  r.residual_norm2 = std::min(r.residual_norm2 * scale * scale, std::numeric_limits<T>::max());
}

template <class T>
PisarenkoResult<T> fit_normalised(std::span<const Complex<T>> b, T lambda, T kernel_shift,
                                  int order, const PisarenkoOptions<T>& options) noexcept {
  PisarenkoResult<T> out;
  const int n = static_cast<int>(b.size());
  if (n < 2 || n > kMaxSize || order < 0 || order > n - 1) {
    out.status = PixelStatus::bad_parameter;
    return out;
  }
  out.order = order;
  out.multiplicity = n - order;
  out.uniform_lambda = std::isfinite(lambda) ? lambda : T(0);
  out.uniform_density = out.uniform_lambda / T(kTwoPi);
  out.roots_converged = true;
  const T b0_sparse = b[0].real() - out.uniform_lambda;  // Eq. 4 with b0 − λ_min in place of b0
  if (order == 0 || !(b0_sparse > T(0))) {
    out.status = PixelStatus::no_return;
    return out;
  }
  // Kernel vector: the order-K predictor a of B − shift·I; roots of c*·s(φ) = Σ conj(a_j) z^j.
  const Levinson<T> kernel = levinson_shifted<T>(b.first(order + 1), kernel_shift);
  if (kernel.failed_at >= 0 && kernel.failed_at < order) {
    out.status = PixelStatus::numerical_failure;  // shift not below λ_min of the section
    out.roots_converged = false;
    return out;
  }
  std::array<Complex<T>, kMaxSize> coefficients{};
  for (int j = 0; j <= order; ++j) coefficients[j] = std::conj(kernel.predictor[j]);
  std::array<Complex<T>, kMaxPolynomialDegree> roots{};
  const int found = polynomial_roots<T>(
      std::span<const Complex<T>>(coefficients.data(), static_cast<std::size_t>(order) + 1), roots);
  out.roots_converged = found >= 0;
  const int count = std::clamp(found >= 0 ? found : order, 0, kMaxOrder);
  std::array<T, kMaxOrder> phase{};
  std::array<T, kMaxOrder> weight{};
  for (int k = 0; k < count; ++k) {
    const T radius = std::abs(roots[k]);
    out.max_radius_deviation = std::max(out.max_radius_deviation, std::abs(radius - T(1)));
    phase[k] = wrap_phase(std::arg(roots[k]));  // projection onto the unit circle
  }
  sort_by_phase(phase, weight, count);
  const T min_weight = options.min_relative_weight * b0_sparse;
  // free_uniform: the uniform part absorbs b0, so the j = 0 equation carries no information.
  const int first = options.free_uniform ? 1 : 0;
  int kept = solve_weights(b, b0_sparse, phase, weight, count, min_weight, first, out.dropped);

  // Merge returns closer than merge_distance (circular neighbours), then re-solve the weights.
  bool merged_any = false;
  while (kept > 1) {
    int best = -1;
    T best_gap = options.merge_distance;
    for (int k = 0; k < kept; ++k) {
      const int next = (k + 1) % kept;
      const T gap = next == 0 ? phase[0] + T(kTwoPi) - phase[k] : phase[next] - phase[k];
      if (gap < best_gap) {
        best_gap = gap;
        best = k;
      }
    }
    if (best < 0) break;
    const int next = (best + 1) % kept;
    const Complex<T> mean =
        weight[best] * std::polar(T(1), phase[best]) + weight[next] * std::polar(T(1), phase[next]);
    phase[best] = mean == Complex<T>(0) ? phase[best] : wrap_phase(std::arg(mean));
    weight[best] += weight[next];
    for (int k = next; k + 1 < kept; ++k) {
      phase[k] = phase[k + 1];
      weight[k] = weight[k + 1];
    }
    --kept;
    ++out.merged;
    merged_any = true;
    sort_by_phase(phase, weight, kept);
  }
  if (merged_any) {
    kept = solve_weights(b, b0_sparse, phase, weight, kept, min_weight, first, out.dropped);
  }

  refine(b, b0_sparse, phase, weight, kept, first, options.refine_iterations);
  sort_by_phase(phase, weight, kept);  // and measure how well Eq. 4 is met:
  T norm2 = 0;
  for (int j = first; j < n; ++j) norm2 += j == 0 ? b0_sparse * b0_sparse : std::norm(b[j]);
  out.residual_norm2 = residual_norm2(b, b0_sparse, phase, weight, kept, first);
  out.residual = norm2 > T(0) ? std::sqrt(out.residual_norm2 / norm2) : T(0);
  if (options.free_uniform) {
    T total = 0;
    for (int k = 0; k < kept; ++k) total += weight[k];
    out.uniform_lambda = b[0].real() - total;
    out.uniform_density = out.uniform_lambda / T(kTwoPi);
  }
  out.count = kept;
  for (int k = 0; k < kept; ++k) {
    out.phase[k] = phase[k];
    out.weight[k] = weight[k];
  }
  if (!out.roots_converged) {
    out.status = PixelStatus::numerical_failure;
  } else if (out.merged > 0) {
    out.status = PixelStatus::merged_returns;
  } else if (kept == 0) {
    out.status = PixelStatus::no_return;
  }
  return out;
}

}  // namespace

template <class T>
PisarenkoResult<T> pisarenko_fit(std::span<const Complex<T>> b, T lambda, T kernel_shift, int order,
                                 const PisarenkoOptions<T>& options) noexcept {
  std::array<Complex<T>, kMaxSize> normalised{};
  const std::size_t n = std::min(b.size(), static_cast<std::size_t>(kMaxSize));
  const T scale = b.size() <= static_cast<std::size_t>(kMaxSize) ? normalise(b, normalised) : T(0);
  if (!(scale > T(0))) return fit_normalised<T>(b, lambda, kernel_shift, order, options);
  auto out = fit_normalised<T>(std::span<const Complex<T>>(normalised.data(), n), lambda / scale,
                               kernel_shift / scale, order, options);
  rescale(out, scale);
  out.scale = scale;
  return out;
}

template <class T>
PisarenkoResult<T> pisarenko(std::span<const Complex<T>> b,
                             const PisarenkoOptions<T>& options) noexcept {
  PisarenkoResult<T> out;
  const int n = static_cast<int>(b.size());
  if (n < 2 || n > kMaxSize) {
    out.status = PixelStatus::bad_parameter;
    return out;
  }
  for (const auto& v : b) {
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) {
      out.status = PixelStatus::invalid_measurement;
      return out;
    }
  }
  if (!(b[0].real() > options.no_signal_level)) {
    out.status = PixelStatus::no_signal;
    return out;
  }
  std::array<Complex<T>, kMaxSize> normalised{};
  const T scale = normalise(b, normalised);  // > 0: b0 > 0 here
  const std::span<const Complex<T>> bn(normalised.data(), b.size());
  const MinEigen<T> eig = min_eigen<T>(bn, options.degeneracy_tolerance);
  out = fit_normalised<T>(bn, eig.lambda, eig.lower, eig.order, options);
  rescale(out, scale);
  out.eigen_converged = eig.converged;
  out.scale = scale;
  out.section_excess = eig.scale > T(0) ? eig.section_excess[eig.order] / eig.scale : T(0);
  // Priority: the physics (Prop. 1) first, then numerics, then merging.
  if (eig.lambda < -options.validity_tolerance * eig.scale) {
    out.status = PixelStatus::invalid_measurement;
  } else if (!eig.converged) {
    out.status = PixelStatus::numerical_failure;
  } else if (out.status == PixelStatus::ok && eig.order < n - 1 &&
             out.section_excess > options.merge_evidence) {
    // The order dropped below m although the data are not degenerate at rounding level:
    // returns closer than the resolution were merged by the order choice.
    out.status = PixelStatus::merged_returns;
  }
  return out;
}

#define TOFPIPE_INSTANTIATE_PISARENKO(T)                                               \
  template PisarenkoResult<T> pisarenko<T>(std::span<const Complex<T>>,                \
                                           const PisarenkoOptions<T>&) noexcept;       \
  template PisarenkoResult<T> pisarenko_fit<T>(std::span<const Complex<T>>, T, T, int, \
                                               const PisarenkoOptions<T>&) noexcept;

TOFPIPE_INSTANTIATE_PISARENKO(float)
TOFPIPE_INSTANTIATE_PISARENKO(double)

#undef TOFPIPE_INSTANTIATE_PISARENKO

}  // namespace tofpipe::core
