// The bracket iteration of min_eigen (Cybenko & Van Loan 1986: Newton upper bounds from PD
// points, Illinois secant on the prediction error of the failing order, bisection safeguard),
// with a caller's early stop. Private to core/src: toeplitz.cpp's min_eigen runs it to the
// rounding floor; model selection (model_selection.cpp) stops it as soon as the bracket settles
// the only question it asks (docs/conventions.md §7, "Model selection with a return cap").
#pragma once

#include <algorithm>
#include <array>
#include <limits>
#include <span>

#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core::detail {

template <class T>
struct EigenBracket {
  bool valid = false;    ///< false: no PD start point (cannot happen for finite input)
  bool stopped = false;  ///< the caller's stop() ended the iteration before the floor
  int iterations = 0;    ///< Levinson runs after the Gershgorin start (+ the probe at 0)
  T lo = 0;              ///< B − lo·I verified positive definite: λ_min(B) > lo
  T hi = 0;              ///< λ_min(B) ≤ hi (Newton bound or a failed run)
  Levinson<T> at_lo{};   ///< the run at lo
};

/// stop(at_lo, lo, hi) → bool is asked before every iteration; true ends it. `scale` is
/// |b0| + 2Σ|b_j| > 0 and finite, b finite (the caller checks both).
template <class T, class Stop>
EigenBracket<T> min_eigen_bracket(std::span<const Complex<T>> b, T scale, Stop&& stop) noexcept {
  EigenBracket<T> r;
  const int m = static_cast<int>(b.size()) - 1;
  const T b0 = b[0].real();
  constexpr T eps = std::numeric_limits<T>::epsilon();
  // Below every Gershgorin disc, with a margin so that B − lo·I is PD despite rounding.
  T lo = b0 - (scale - std::abs(b0)) - T(16) * eps * scale;
  T hi = b0;  // Rayleigh quotient of e₀
  Levinson<T> at_lo = levinson_shifted<T>(b, lo);
  for (int guard = 0; !at_lo.positive_definite && guard < 8; ++guard) {
    lo -= scale;
    at_lo = levinson_shifted<T>(b, lo);
  }
  if (!at_lo.positive_definite) return r;  // cannot happen for finite input; stay bounded
  r.valid = true;

  // Newton step from a PD point x: for every order k, E_k(λ) is concave and decreasing with
  // E_k' = −‖a_k‖², so x + E_k/‖a_k‖² ≥ λ_min(B_{k+1}) ≥ λ_min(B) (Cauchy interlacing).
  auto newton_upper = [m](const Levinson<T>& at, T x, T bound) noexcept {
    for (int k = 0; k <= m; ++k) {
      bound = std::min(bound, x + at.prediction_error[k] / at.predictor_norm2[k]);
    }
    return bound;
  };
  hi = newton_upper(at_lo, lo, hi);
  bool hi_evaluated = false;
  Levinson<T> at_hi;
  // Illinois modification of regula falsi: each time the failing end is retained, its function
  // value is halved, so the secant cannot creep towards the root from one side only.
  T hi_weight = T(1);
  // Valid data have λ_min ≥ 0 and sparse data λ_min ≈ 0: the plain recursion (shift 0) is the
  // most informative first probe, far better than the Gershgorin bound.
  if (lo < T(0) && hi > T(0)) {
    const Levinson<T> at_zero = levinson_shifted<T>(b, T(0));
    if (at_zero.positive_definite) {
      lo = T(0);
      at_lo = at_zero;
      hi = newton_upper(at_lo, lo, hi);
    } else {
      hi = T(0);
      at_hi = at_zero;
      hi_evaluated = true;
    }
  }
  const T stop_width = T(4) * eps * scale;
  constexpr int kMaxIterations = 100;
  // Widths after the last three evaluations: if three evaluations did not halve the bracket,
  // the secant is misled (failure at a lower order than the root's) and we bisect.
  std::array<T, 3> width_history{std::numeric_limits<T>::infinity(),
                                 std::numeric_limits<T>::infinity(),
                                 std::numeric_limits<T>::infinity()};
  int it = 0;
  for (; it < kMaxIterations && hi - lo > stop_width; ++it) {
    if (stop(static_cast<const Levinson<T>&>(at_lo), lo, hi)) {
      r.stopped = true;
      break;
    }
    T x;
    if (!hi_evaluated) {
      x = hi;  // Newton point: an upper bound; evaluating it yields E_j(hi) for the secant.
    } else {
      // Secant on the prediction error of the order at which the run at hi failed: the chord of
      // a concave function undershoots its root, so x lands at or below λ_min(B_{j+1}).
      const int j = std::max(at_hi.failed_at, 0);
      const T e_lo = at_lo.prediction_error[j];
      const T e_hi = hi_weight * at_hi.prediction_error[j];
      x = (e_lo - e_hi > T(0)) ? lo + e_lo * (hi - lo) / (e_lo - e_hi) : T(0.5) * (lo + hi);
      // Near a (numerically fuzzy) root the secant lands next to hi and fails again through
      // rounding: stay at least the rounding floor below hi so the next PD point closes the gap.
      x = std::min(x, hi - stop_width);
      const bool slow = (hi - lo) > T(0.5) * width_history[it % 3];
      if (!(x > lo && x < hi) || slow) x = T(0.5) * (lo + hi);
    }
    if (!(x > lo && x <= hi)) break;  // no representable progress left
    const Levinson<T> at_x = levinson_shifted<T>(b, x);
    if (at_x.positive_definite) {
      lo = x;
      at_lo = at_x;
      const T new_hi = newton_upper(at_lo, lo, hi);
      hi_evaluated = hi_evaluated && new_hi >= hi;
      hi_weight *= T(0.5);
      hi = std::max(new_hi, lo);
    } else {
      hi = x;
      at_hi = at_x;
      hi_evaluated = true;
      hi_weight = T(1);
    }
    width_history[it % 3] = hi - lo;  // read back three evaluations later
  }
  r.iterations = it + 1;  // + the probe at shift 0 (the Gershgorin run is not counted)
  r.lo = lo;
  r.hi = hi;
  r.at_lo = at_lo;
  return r;
}

/// The MinEigen fields a bracket determines: iterations, lower, upper, λ (midpoint), converged
/// and the section excesses ρ_k = E_k(lo)/‖a_k(lo)‖², k = 0..m (toeplitz.hpp).
template <class T>
void fill_from_bracket(const EigenBracket<T>& bracket, int m, T scale, MinEigen<T>& r) noexcept {
  constexpr T eps = std::numeric_limits<T>::epsilon();
  r.iterations = bracket.iterations;
  r.lower = bracket.lo;
  r.upper = bracket.hi;
  r.lambda = bracket.lo + T(0.5) * (bracket.hi - bracket.lo);
  r.converged = (bracket.hi - bracket.lo) <= T(64) * T(m + 1) * eps * scale;
  for (int k = 0; k <= m; ++k)
    r.section_excess[k] = bracket.at_lo.prediction_error[k] / bracket.at_lo.predictor_norm2[k];
}

}  // namespace tofpipe::core::detail
