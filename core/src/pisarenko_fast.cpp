// Fast float Pisarenko estimate and range (seed 000, Theorem 2, Eq. 4, Sec. 5.1). The algorithm is
// the reference one (pisarenko.cpp, toeplitz.cpp, polynomial.cpp; docs/conventions.md Sec. 3, 5,
// 6) specialised on the order M at compile time. Why it is faster:
//  * complex arithmetic written out on (re, im) floats: std::complex<float> multiplication checks
//    its result for NaN and calls __mulsc3, division calls __divsc3 (C99 Annex G inf recovery);
//    every input here is normalised to ‖B‖ ≤ 1 first, so those paths can never be needed, and
//    without them the compiler unrolls and schedules the O(m²) loops;
//  * fixed-size arrays (M + 1) instead of kMaxOrder-sized ones that are zeroed per call;
//  * the Vandermonde powers e^{ijφ_k} come from the roots' unit vectors z_k/|z_k| (no sin/cos);
//  * the order-K kernel predictor is the order-K stage of the Levinson run already made at the
//    PD shift when K = M, and a K-stage rerun otherwise (the reference reruns it in the fit);
//  * one Gauss–Newton polishing step by default instead of three (kFastRefineIterations).
#include "tofpipe/core/pisarenko_fast.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tofpipe::core {
namespace {

constexpr float kEps = std::numeric_limits<float>::epsilon();
constexpr float kTwoPiF = float(kTwoPi);

/// A complex float without the C99 Annex G recovery paths (see the file comment).
struct Cx {
  float re;
  float im;
};
inline Cx operator+(Cx a, Cx b) noexcept {
  return {a.re + b.re, a.im + b.im};
}
inline Cx operator-(Cx a, Cx b) noexcept {
  return {a.re - b.re, a.im - b.im};
}
inline Cx operator*(Cx a, Cx b) noexcept {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
inline Cx operator*(float s, Cx a) noexcept {
  return {s * a.re, s * a.im};
}
inline Cx conj(Cx a) noexcept {
  return {a.re, -a.im};
}
inline float norm(Cx a) noexcept {
  return a.re * a.re + a.im * a.im;
}
/// a / b; callers guarantee b ≠ 0.
inline Cx divide(Cx a, Cx b) noexcept {
  const float inv = 1.0f / norm(b);
  return {(a.re * b.re + a.im * b.im) * inv, (a.im * b.re - a.re * b.im) * inv};
}
inline bool finite(Cx a) noexcept {
  return std::isfinite(a.re) && std::isfinite(a.im);
}

inline float wrap_phase(float phase) noexcept {
  if (!std::isfinite(phase)) return 0.0f;
  if (phase < 0.0f) phase += kTwoPiF;
  if (phase >= kTwoPiF) phase -= kTwoPiF;
  if (phase < 0.0f || phase >= kTwoPiF) phase = 0.0f;  // rounding of −tiny + 2π
  return phase;
}

// ---- Levinson–Durbin on B − shift·I (docs/conventions.md Sec. 2)
// ---------------------------------

template <int M>
struct Run {
  bool positive_definite = false;
  int failed_at = -1;
  float error[M + 1];  ///< E_k
  float norm2[M + 1];  ///< ‖a^{(k)}‖² = −dE_k/dλ
  Cx a[M + 1];         ///< predictor of the last order reached
};

/// Runs orders 1..order (≤ M) on the leading section; same early stop as levinson_shifted.
template <int M>
[[gnu::always_inline]] inline void levinson_run(const Cx* b, float shift, int order,
                                                Run<M>& r) noexcept {
  r.a[0] = {1.0f, 0.0f};
  r.norm2[0] = 1.0f;
  float e = b[0].re - shift;
  r.error[0] = e;
  r.positive_definite = false;
  if (!(e > 0.0f)) {
    r.failed_at = 0;
    return;
  }
#pragma GCC unroll 8
  for (int k = 1; k <= order; ++k) {
    // Δ_k = Σ_{l<k} b_{k−l} a_l, κ_k = −Δ_k / E_{k−1}.
    Cx delta = b[k];
#pragma GCC unroll 8
    for (int l = 1; l < k; ++l) delta = delta + b[k - l] * r.a[l];
    const float minus_inverse = -1.0f / e;
    const Cx kappa{delta.re * minus_inverse, delta.im * minus_inverse};
    r.a[k] = {0.0f, 0.0f};
#pragma GCC unroll 8
    for (int l = 0, q = k; l <= q; ++l, --q) {
      const Cx al = r.a[l];
      const Cx aq = r.a[q];
      r.a[l] = al + kappa * conj(aq);
      if (l != q) r.a[q] = aq + kappa * conj(al);
    }
    e *= 1.0f - norm(kappa);
    r.error[k] = e;
    float n2 = 0.0f;
#pragma GCC unroll 8
    for (int l = 0; l <= k; ++l) n2 += norm(r.a[l]);
    r.norm2[k] = n2;
    if (!(e > 0.0f) || !std::isfinite(e)) {
      r.failed_at = k;
      return;
    }
  }
  r.failed_at = -1;
  r.positive_definite = true;
}

// ---- smallest eigenvalue: Cybenko–Van Loan bracket (docs/conventions.md Sec. 3)
// ------------------

struct EigenFast {
  bool ok = false;  ///< false: a degenerate case the reference handles (caller falls back)
  float lambda = 0;
  float lower = 0;
  float upper = 0;
  float scale = 0;
  int order = 0;
  bool converged = false;
  float section_excess = 0;  ///< ρ_order (absolute, normalised units)
};

/// Same iteration as min_eigen() (toeplitz.cpp): Newton upper bounds from PD points, Illinois
/// secant on the failing order, bisection when three runs did not halve the bracket. `kernel`
/// receives the order-K predictor at the PD shift `lower`. (Laguerre's method on det(B − λI),
/// with the derivative recursion, was tried and needs as many runs on noisy data: the two
/// nearly equal smallest eigenvalues look like a double root until the iterate is within their
/// gap, where it converges linearly with ratio ≈ 1/4.)
template <int M>
EigenFast min_eigen_fast(const Cx* b, float relative_degeneracy_tolerance,
                         Run<M>& kernel) noexcept {
  EigenFast r;
  float scale = std::abs(b[0].re);
  for (int j = 1; j <= M; ++j) scale += 2.0f * std::sqrt(norm(b[j]));
  r.scale = scale;
  if (!(scale > 0.0f) || !std::isfinite(scale)) return r;
  const float b0 = b[0].re;
  Run<M> slots[3];
  Run<M>* at_lo = &slots[0];
  Run<M>* at_hi = &slots[1];
  Run<M>* at_x = &slots[2];
  const auto newton_upper = [](const Run<M>& at, float x, float bound) noexcept {
    for (int k = 0; k <= M; ++k) bound = std::min(bound, x + at.error[k] / at.norm2[k]);
    return bound;
  };
  // Valid data have λ_min ≥ 0 and sparse data λ_min ≈ 0: shift 0 is the most informative probe,
  // and when it is PD (most valid pixels) the Gershgorin run of min_eigen() is not needed.
  float lo = 0.0f;
  float hi = b0;  // Rayleigh quotient of e₀
  bool hi_evaluated = false;
  float hi_weight = 1.0f;
  levinson_run<M>(b, 0.0f, M, *at_lo);
  if (at_lo->positive_definite) {
    hi = newton_upper(*at_lo, lo, hi);
  } else {
    std::swap(at_hi, at_lo);
    // Below every Gershgorin disc, with a margin so that B − lo·I is PD despite rounding.
    lo = b0 - (scale - std::abs(b0)) - 16.0f * kEps * scale;
    levinson_run<M>(b, lo, M, *at_lo);
    for (int guard = 0; !at_lo->positive_definite && guard < 8; ++guard) {
      lo -= scale;
      levinson_run<M>(b, lo, M, *at_lo);
    }
    if (!at_lo->positive_definite) return r;
    hi = std::min(newton_upper(*at_lo, lo, hi), 0.0f);
    hi_evaluated = hi == 0.0f;  // at_hi is the failed run at 0; else the bound is probed next
    if (!(hi > lo)) hi = lo;
  }
  const float stop_width = 4.0f * kEps * scale;
  constexpr float kNewtonBackoff =
      0.1f;  // measured: 0 / 0.05 / 0.1 / 0.25 → 10.9 / 8.5 / 7.5 / 8.6 runs
  constexpr float kInf = std::numeric_limits<float>::infinity();
  float width_history[3] = {kInf, kInf, kInf};
  for (int it = 0; it < 100 && hi - lo > stop_width; ++it) {
    float x;
    if (!hi_evaluated) {
      // The Newton bound overshoots λ_min only slightly (on noisy data by 3–5 % of the bracket at m
      // = 3): probing just below it instead of at it usually lands a PD point next to λ_min, where
      // the next Newton bound is quadratically tight; a failure there is a tighter upper end
      // for the secant. (min_eigen() probes the bound itself, which always fails.)
      x = hi - kNewtonBackoff * (hi - lo);
    } else {
      const int j = std::max(at_hi->failed_at, 0);
      const float e_lo = at_lo->error[j];
      const float e_hi = hi_weight * at_hi->error[j];
      x = (e_lo - e_hi > 0.0f) ? lo + e_lo * (hi - lo) / (e_lo - e_hi) : 0.5f * (lo + hi);
      x = std::min(x, hi - stop_width);
      const bool slow = (hi - lo) > 0.5f * width_history[it % 3];
      if (!(x > lo && x < hi) || slow) x = 0.5f * (lo + hi);
    }
    if (!(x > lo && x <= hi)) break;
    levinson_run<M>(b, x, M, *at_x);
    if (at_x->positive_definite) {
      lo = x;
      std::swap(at_lo, at_x);
      const float new_hi = newton_upper(*at_lo, lo, hi);
      hi_evaluated = hi_evaluated && new_hi >= hi;
      hi_weight *= 0.5f;
      hi = std::max(new_hi, lo);
    } else {
      hi = x;
      std::swap(at_hi, at_x);
      hi_evaluated = true;
      hi_weight = 1.0f;
    }
    width_history[it % 3] = hi - lo;
  }
  r.lower = lo;
  r.upper = hi;
  r.lambda = lo + 0.5f * (hi - lo);
  r.converged = (hi - lo) <= 64.0f * float(M + 1) * kEps * scale;
  const float degeneracy = std::max(relative_degeneracy_tolerance * scale, hi - lo);
  int order = M;
  for (int k = 0; k <= M; ++k) {
    if (at_lo->error[k] / at_lo->norm2[k] <= degeneracy) {
      order = k;
      break;
    }
  }
  r.order = order;
  r.section_excess = at_lo->error[order] / at_lo->norm2[order];
  if (order == M) {
    kernel = *at_lo;
  } else {
    levinson_run<M>(b, lo, order, kernel);  // the order-K stage at the same shift
  }
  r.ok = true;
  return r;
}

// ---- kernel polynomial roots: Aberth–Ehrlich (docs/conventions.md Sec. 5) ----------------------

/// Start points of degree n: the reference's rotated circle, radius 1 (the kernel polynomial's
/// roots lie on the unit circle for valid data). Built once.
struct StartTable {
  Cx point[kMaxOrder + 1][kMaxOrder];
  StartTable() noexcept {
    for (int n = 1; n <= kMaxOrder; ++n) {
      for (int i = 0; i < n; ++i) {
        const double angle = kTwoPi * (i + 0.25) / n + 0.4;
        point[n][i] = {float(std::cos(angle)), float(std::sin(angle))};
      }
    }
  }
};

struct Horner {
  Cx value;
  Cx derivative;
  float magnitude_bound;
};

template <int M>
inline Horner evaluate(const Cx* c, const float* magnitude, int n, Cx z) noexcept {
  Cx p = c[n];
  Cx dp{0.0f, 0.0f};
  const float az = std::sqrt(norm(z));
  float bound = magnitude[n];
  for (int k = n - 1; k >= 0; --k) {
    dp = dp * z + p;
    p = p * z + c[k];
    bound = bound * az + magnitude[k];
  }
  return {p, dp, bound};
}

/// Roots of the monic degree-n polynomial c (n ≤ M). Returns false when, as in
/// polynomial_roots(), a root misses 64× the backward-error bound after 200 sweeps.
template <int M>
bool aberth(const Cx* c, int n, Cx* z) noexcept {
  if (n == 1) {
    z[0] = {-c[0].re, -c[0].im};
    return finite(z[0]);
  }
  float magnitude[M + 1];
  for (int k = 0; k <= n; ++k) magnitude[k] = std::sqrt(norm(c[k]));
  static const StartTable starts;
  for (int i = 0; i < n; ++i) z[i] = starts.point[n][i];
  bool done[M] = {};
  int remaining = n;
  for (int it = 0; it < 200 && remaining > 0; ++it) {
    for (int i = 0; i < n; ++i) {
      if (done[i]) continue;
      const Horner e = evaluate<M>(c, magnitude, n, z[i]);
      const float backward = 4.0f * float(n) * kEps * e.magnitude_bound;
      if (norm(e.value) <= backward * backward) {
        done[i] = true;
        --remaining;
        continue;
      }
      Cx repulsion{0.0f, 0.0f};
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        const Cx d = z[i] - z[j];
        const float d2 = norm(d);
        if (d2 > 0.0f) repulsion = repulsion + (1.0f / d2) * conj(d);
      }
      Cx step;
      if (norm(e.derivative) == 0.0f) {
        step = {kEps * (1.0f + std::sqrt(norm(z[i]))), 0.0f};
      } else {
        const Cx newton = divide(e.value, e.derivative);
        const Cx denominator = Cx{1.0f, 0.0f} - newton * repulsion;
        step = norm(denominator) == 0.0f ? newton : divide(newton, denominator);
      }
      z[i] = z[i] - step;
      if (!finite(z[i])) z[i] = {std::cos(float(i)), std::sin(float(i))};
      if (norm(step) <= kEps * kEps * norm(z[i])) {
        done[i] = true;
        --remaining;
      }
    }
  }
  // One Newton polishing step per root, kept only if it lowers |p| (the reference tries two).
  for (int i = 0; i < n; ++i) {
    const Horner e = evaluate<M>(c, magnitude, n, z[i]);
    if (norm(e.derivative) == 0.0f) continue;
    const Cx candidate = z[i] - divide(e.value, e.derivative);
    if (norm(evaluate<M>(c, magnitude, n, candidate).value) < norm(e.value)) z[i] = candidate;
  }
  if (remaining > 0) {
    for (int i = 0; i < n; ++i) {
      if (done[i]) continue;
      const Horner e = evaluate<M>(c, magnitude, n, z[i]);
      const float loose = 64.0f * float(n) * kEps * e.magnitude_bound;
      if (!(norm(e.value) <= loose * loose)) return false;
    }
  }
  return true;
}

/// Principal square root; |w| is formed directly (the callers' coefficients are normalised).
inline Cx complex_sqrt(Cx w) noexcept {
  const float r = std::sqrt(norm(w));
  if (!(r > 0.0f)) return {0.0f, 0.0f};
  if (w.re >= 0.0f) {
    const float t = std::sqrt(0.5f * (r + w.re));
    return {t, w.im / (2.0f * t)};
  }
  const float t = std::sqrt(0.5f * (r - w.re));
  return {std::abs(w.im) / (2.0f * t), std::copysign(t, w.im)};
}

/// Closed-form roots of the monic quadratic (n = 2, stable form z₁ = −(c₁ ± √Δ)/2, z₂ = c₀/z₁) or
/// cubic (n = 3, Cardano on the depressed cubic), then one Newton step per root on the original
/// polynomial, each kept only if it lowers |p|. Accepted only if every root meets the loose
/// backward-error bound of polynomial_roots() (64·n·eps·Σ|c_k||z|^k) and Vieta's Σ z_k = −c_{n−1}
/// holds to 1e-4 (two roots polished onto one would break it); otherwise the caller runs
/// Aberth. About 3× cheaper than Aberth's 4–5 sweeps.
template <int M>
bool closed_form_roots(const Cx* c, int n, Cx* z) noexcept {
  if (n == 2) {
    const Cx discriminant = c[1] * c[1] - 4.0f * c[0];
    Cx root = complex_sqrt(discriminant);
    // Choose the sign that avoids cancellation in c₁ + √Δ.
    if (c[1].re * root.re + c[1].im * root.im < 0.0f) root = {-root.re, -root.im};
    const Cx q = -0.5f * (c[1] + root);
    if (!(norm(q) > 0.0f)) return false;
    z[0] = q;
    z[1] = divide(c[0], q);
  } else if (n == 3) {
    const Cx third_c2 = (1.0f / 3.0f) * c[2];
    const Cx c2_squared = c[2] * c[2];
    const Cx p = c[1] - (1.0f / 3.0f) * c2_squared;
    const Cx q = (2.0f / 27.0f) * (c2_squared * c[2]) - third_c2 * c[1] + c[0];
    const Cx half_q = 0.5f * q;
    const Cx p_third = (1.0f / 3.0f) * p;
    const Cx discriminant = half_q * half_q + p_third * p_third * p_third;
    Cx root = complex_sqrt(discriminant);
    if (half_q.re * root.re + half_q.im * root.im > 0.0f) root = {-root.re, -root.im};
    const Cx u_cubed = root - half_q;  // −q/2 ± √Δ with the larger modulus
    const float modulus = std::sqrt(norm(u_cubed));
    Cx u{0.0f, 0.0f};
    if (modulus > 0.0f) {
      const float angle = std::atan2(u_cubed.im, u_cubed.re) * (1.0f / 3.0f);
      const float radius = std::cbrt(modulus);
      u = {radius * std::cos(angle), radius * std::sin(angle)};
    }
    // v = −p/(3u) (u = 0 only for p = q = 0: a triple root at t = 0).
    const Cx v = norm(u) > 0.0f ? divide(-1.0f * p_third, u) : Cx{0.0f, 0.0f};
    constexpr Cx omega{-0.5f, 0.86602540378f};  // e^{2πi/3}
    constexpr Cx omega_bar{-0.5f, -0.86602540378f};
    z[0] = u + v - third_c2;
    z[1] = omega * u + omega_bar * v - third_c2;
    z[2] = omega_bar * u + omega * v - third_c2;
  } else {
    return false;
  }
  float magnitude[M + 1];
  for (int k = 0; k <= n; ++k) magnitude[k] = std::sqrt(norm(c[k]));
  Cx sum{0.0f, 0.0f};
  constexpr int kPolishSteps = 1;
  for (int i = 0; i < n; ++i) {
    if (!finite(z[i])) return false;
    Horner e = evaluate<M>(c, magnitude, n, z[i]);
    for (int pass = 0; pass < kPolishSteps && norm(e.derivative) > 0.0f; ++pass) {
      const Cx candidate = z[i] - divide(e.value, e.derivative);
      const Horner at = evaluate<M>(c, magnitude, n, candidate);
      if (!(norm(at.value) < norm(e.value))) break;
      z[i] = candidate;
      e = at;
    }
    const float loose = 64.0f * float(n) * kEps * e.magnitude_bound;
    if (!(norm(e.value) <= loose * loose)) return false;
    sum = sum + z[i];
  }
  const Cx vieta = sum + c[n - 1];
  return norm(vieta) <= 1e-8f * (1.0f + norm(c[n - 1]));
}

// ---- weights of Eq. 4: Householder least squares (pisarenko.cpp) --------------------------------

template <int M>
struct Returns {
  int count = 0;
  float phase[M];
  float weight[M];
  Cx unit[M];  ///< e^{iφ_k}
};

template <int M>
void sort_by_phase(Returns<M>& r) noexcept {
  for (int i = 1; i < r.count; ++i) {
    for (int k = i; k > 0 && r.phase[k] < r.phase[k - 1]; --k) {
      std::swap(r.phase[k], r.phase[k - 1]);
      std::swap(r.weight[k], r.weight[k - 1]);
      std::swap(r.unit[k], r.unit[k - 1]);
    }
  }
}

/// e[j][k] = unit_k^j, j = 0..M.
template <int M>
inline void unit_powers(const Returns<M>& r, Cx (&e)[M + 1][M]) noexcept {
  for (int k = 0; k < r.count; ++k) {
    Cx power{1.0f, 0.0f};
    for (int j = 0; j <= M; ++j) {
      e[j][k] = power;
      power = power * r.unit[k];
    }
  }
}

/// Column-major least squares min ‖A x − y‖ (rows ≤ 2(M+1), cols ≤ 2M): the reference's
/// Householder QR with the same rank rule (|R_cc| ≤ rank_tolerance · max |R| ⇒ dependent, x = 0).
template <int M>
void least_squares(float (&a)[2 * M][2 * (M + 1)], float (&y)[2 * (M + 1)], int rows, int cols,
                   float rank_tolerance, float* x, bool* dependent) noexcept {
  float diagonal[2 * M];
  for (int c = 0; c < cols; ++c) {
    float norm2 = 0.0f;
    for (int r = c; r < rows; ++r) norm2 += a[c][r] * a[c][r];
    const float length = std::sqrt(norm2);
    if (length == 0.0f) {
      diagonal[c] = 0.0f;
      continue;
    }
    const float alpha = a[c][c] > 0.0f ? -length : length;
    a[c][c] -= alpha;
    const float vtv = norm2 - 2.0f * alpha * (a[c][c] + alpha) + alpha * alpha;
    if (vtv > 0.0f) {
      const float two_over_vtv = 2.0f / vtv;
      for (int k = c + 1; k < cols; ++k) {
        float dot = 0.0f;
        for (int r = c; r < rows; ++r) dot += a[c][r] * a[k][r];
        const float f = two_over_vtv * dot;
        for (int r = c; r < rows; ++r) a[k][r] -= f * a[c][r];
      }
      float dot = 0.0f;
      for (int r = c; r < rows; ++r) dot += a[c][r] * y[r];
      const float f = two_over_vtv * dot;
      for (int r = c; r < rows; ++r) y[r] -= f * a[c][r];
    }
    diagonal[c] = alpha;
  }
  float largest = 0.0f;
  for (int c = 0; c < cols; ++c) largest = std::max(largest, std::abs(diagonal[c]));
  for (int c = cols - 1; c >= 0; --c) {
    dependent[c] = !(std::abs(diagonal[c]) > rank_tolerance * largest);
    if (dependent[c]) {
      x[c] = 0.0f;
      continue;
    }
    float s = y[c];
    for (int k = c + 1; k < cols; ++k) s -= a[k][c] * x[k];
    x[c] = s / diagonal[c];
  }
}

/// Eq. 4 weights for the current phases over j = first..M (b0 → b0_sparse), dropping
/// non-positive, negligible and dependent ones and re-solving (active set), as solve_weights().
template <int M>
void solve_weights(const Cx* b, float b0_sparse, Returns<M>& r, float min_weight, int first,
                   int& dropped) noexcept {
  const int rows = 2 * (M + 1 - first);
  for (int pass = 0; pass <= M && r.count > 0; ++pass) {
    Cx e[M + 1][M];
    unit_powers<M>(r, e);
    float a[2 * M][2 * (M + 1)];
    float y[2 * (M + 1)];
    for (int j = first; j <= M; ++j) {
      const int row = 2 * (j - first);
      for (int k = 0; k < r.count; ++k) {
        a[k][row] = e[j][k].re;
        a[k][row + 1] = e[j][k].im;
      }
      y[row] = j == 0 ? b0_sparse : b[j].re;
      y[row + 1] = j == 0 ? 0.0f : b[j].im;
    }
    float solution[2 * M];
    bool dependent[2 * M];
    least_squares<M>(a, y, rows, r.count, 64.0f * kEps, solution, dependent);
    int kept = 0;
    for (int k = 0; k < r.count; ++k) {
      const float w = solution[k];
      if (!std::isfinite(w) || w <= min_weight || dependent[k]) continue;
      r.phase[kept] = r.phase[k];
      r.unit[kept] = r.unit[k];
      r.weight[kept] = w;
      ++kept;
    }
    if (kept == r.count) return;
    dropped += r.count - kept;
    r.count = kept;
  }
}

/// ‖b' − Σ_k w_k s(φ_k)‖² over j = first..M.
template <int M>
float residual_norm2(const Cx* b, float b0_sparse, const Returns<M>& r, int first) noexcept {
  Cx e[M + 1][M];
  unit_powers<M>(r, e);
  float r2 = 0.0f;
  for (int j = first; j <= M; ++j) {
    Cx model{0.0f, 0.0f};
    for (int k = 0; k < r.count; ++k) model = model + r.weight[k] * e[j][k];
    const Cx target = j == 0 ? Cx{b0_sparse, 0.0f} : b[j];
    r2 += norm(target - model);
  }
  return r2;
}

/// Gauss–Newton on Eq. 4 in (φ_k, w_k), as refine() in pisarenko.cpp: a step is kept only if it
/// lowers the residual and keeps every weight positive.
template <int M>
void refine(const Cx* b, float b0_sparse, Returns<M>& r, int first, int iterations,
            float& current) noexcept {
  const int rows = 2 * (M + 1 - first);
  for (int it = 0; it < iterations && r.count > 0; ++it) {
    if (!(current > 0.0f)) return;
    Cx e[M + 1][M];
    unit_powers<M>(r, e);
    float jac[2 * M][2 * (M + 1)];
    float residual[2 * (M + 1)];
    for (int j = first; j <= M; ++j) {
      const int row = 2 * (j - first);
      Cx model{0.0f, 0.0f};
      for (int k = 0; k < r.count; ++k) {
        const Cx p = e[j][k];
        model = model + r.weight[k] * p;
        // ∂/∂φ_k (w_k e^{ijφ_k}) = i j w_k e^{ijφ_k};  ∂/∂w_k = e^{ijφ_k}.
        jac[k][row] = -float(j) * r.weight[k] * p.im;
        jac[k][row + 1] = float(j) * r.weight[k] * p.re;
        jac[r.count + k][row] = p.re;
        jac[r.count + k][row + 1] = p.im;
      }
      const Cx target = j == 0 ? Cx{b0_sparse, 0.0f} : b[j];
      residual[row] = target.re - model.re;
      residual[row + 1] = target.im - model.im;
    }
    float step[2 * M];
    bool dependent[2 * M];
    least_squares<M>(jac, residual, rows, 2 * r.count, 64.0f * kEps, step, dependent);
    Returns<M> candidate = r;
    for (int k = 0; k < r.count; ++k) {
      candidate.phase[k] = wrap_phase(r.phase[k] + step[k]);
      candidate.unit[k] = {std::cos(candidate.phase[k]), std::sin(candidate.phase[k])};
      candidate.weight[k] = r.weight[k] + step[r.count + k];
      if (!(candidate.weight[k] > 0.0f)) return;
    }
    const float value = residual_norm2<M>(b, b0_sparse, candidate, first);
    if (!(value < current)) return;
    r = candidate;
    current = value;
  }
}

// ---- the estimate
// --------------------------------------------------------------------------------

/// fit_normalised() of pisarenko.cpp on normalised moments with the kernel from min_eigen_fast.
/// Returns false where the reference takes a path this one does not reproduce (caller falls back).
template <int M>
bool fit_fast(const Cx* b, const EigenFast& eig, const Run<M>& kernel,
              const PisarenkoOptions<float>& options, PisarenkoResult<float>& out) noexcept {
  const int order = eig.order;
  out.order = order;
  out.multiplicity = M + 1 - order;
  out.uniform_lambda = std::isfinite(eig.lambda) ? eig.lambda : 0.0f;
  out.uniform_density = out.uniform_lambda / kTwoPiF;
  out.roots_converged = true;
  const float b0_sparse = b[0].re - out.uniform_lambda;
  if (order == 0 || !(b0_sparse > 0.0f)) {
    out.status = PixelStatus::no_return;
    return true;
  }
  // Roots of Σ conj(a_j) z^j, made monic. A zero leading coefficient would deflate the degree:
  // the reference handles that.
  const Cx lead = conj(kernel.a[order]);
  if (!(norm(lead) > 0.0f) || !std::isfinite(norm(lead))) return false;
  Cx coefficient[M + 1];
  for (int j = 0; j <= order; ++j) coefficient[j] = divide(conj(kernel.a[j]), lead);
  if (!(norm(coefficient[0]) > 0.0f)) return false;  // root at 0: reference path
  for (int j = 0; j <= order; ++j) {
    if (!finite(coefficient[j])) return false;
  }
  Cx root[M];
  out.roots_converged =
      (order == 2 || order == 3) && closed_form_roots<M>(coefficient, order, root);
  if (!out.roots_converged) out.roots_converged = aberth<M>(coefficient, order, root);
  Returns<M> r;
  r.count = order;
  for (int k = 0; k < order; ++k) {
    const float radius = std::sqrt(norm(root[k]));
    out.max_radius_deviation = std::max(out.max_radius_deviation, std::abs(radius - 1.0f));
    r.phase[k] = wrap_phase(std::atan2(root[k].im, root[k].re));
    r.unit[k] = radius > 0.0f && std::isfinite(radius)
                    ? Cx{root[k].re / radius, root[k].im / radius}
                    : Cx{std::cos(r.phase[k]), std::sin(r.phase[k])};
    r.weight[k] = 0.0f;
  }
  if (!std::isfinite(out.max_radius_deviation)) out.max_radius_deviation = 0.0f;
  sort_by_phase<M>(r);
  const float min_weight = options.min_relative_weight * b0_sparse;
  const int first = options.free_uniform ? 1 : 0;
  solve_weights<M>(b, b0_sparse, r, min_weight, first, out.dropped);
  // Merge returns closer than merge_distance (circular neighbours), then re-solve.
  bool merged_any = false;
  while (r.count > 1) {
    int best = -1;
    float best_gap = options.merge_distance;
    for (int k = 0; k < r.count; ++k) {
      const int next = (k + 1) % r.count;
      const float gap = next == 0 ? r.phase[0] + kTwoPiF - r.phase[k] : r.phase[next] - r.phase[k];
      if (gap < best_gap) {
        best_gap = gap;
        best = k;
      }
    }
    if (best < 0) break;
    const int next = (best + 1) % r.count;
    const Cx mean = r.weight[best] * r.unit[best] + r.weight[next] * r.unit[next];
    const float length = std::sqrt(norm(mean));
    if (length > 0.0f && std::isfinite(length)) {
      r.phase[best] = wrap_phase(std::atan2(mean.im, mean.re));
      r.unit[best] = {mean.re / length, mean.im / length};
    }
    r.weight[best] += r.weight[next];
    for (int k = next; k + 1 < r.count; ++k) {
      r.phase[k] = r.phase[k + 1];
      r.weight[k] = r.weight[k + 1];
      r.unit[k] = r.unit[k + 1];
    }
    --r.count;
    ++out.merged;
    merged_any = true;
    sort_by_phase<M>(r);
  }
  if (merged_any) solve_weights<M>(b, b0_sparse, r, min_weight, first, out.dropped);
  float current = residual_norm2<M>(b, b0_sparse, r, first);
  float norm2 = 0.0f;
  for (int j = first; j <= M; ++j) norm2 += j == 0 ? b0_sparse * b0_sparse : norm(b[j]);
  // Polishing cannot improve a fit that already meets Eq. 4 to float rounding (order-m fits are
  // exact by Theorem 2; exact sparse data): skip it there. The bound must be tight: a residual of
  // 32 eps still hid 1e-2 rad phase errors of ill-conditioned free_uniform fits (tested).
  constexpr float kRoundingResidual = 8.0f * kEps;
  if (current > kRoundingResidual * kRoundingResidual * norm2) {
    refine<M>(b, b0_sparse, r, first, options.refine_iterations, current);
  }
  sort_by_phase<M>(r);
  out.residual_norm2 = current;
  out.residual = norm2 > 0.0f ? std::sqrt(current / norm2) : 0.0f;
  if (options.free_uniform) {
    float total = 0.0f;
    for (int k = 0; k < r.count; ++k) total += r.weight[k];
    out.uniform_lambda = b[0].re - total;
    out.uniform_density = out.uniform_lambda / kTwoPiF;
  }
  out.count = r.count;
  for (int k = 0; k < r.count; ++k) {
    out.phase[k] = r.phase[k];
    out.weight[k] = r.weight[k];
  }
  if (!out.roots_converged) {
    out.status = PixelStatus::numerical_failure;
  } else if (out.merged > 0) {
    out.status = PixelStatus::merged_returns;
  } else if (r.count == 0) {
    out.status = PixelStatus::no_return;
  }
  return true;
}

/// pisarenko() of pisarenko.cpp for order M after the caller's validation. `pre` > 0 is a
/// finite, normal pre-scale of b (so that squares cannot overflow).
template <int M>
bool estimate(std::span<const Complex<float>> b, float pre, const PisarenkoOptions<float>& options,
              PisarenkoResult<float>& out) noexcept {
  // Normalise to scale |b0| + 2Σ|b_j| = 1 in two steps: by the overflow-safe pre-scale, then by
  // the exact scale of the pre-scaled values (≈ 1..1.5).
  Cx bn[M + 1];
  const float inverse_pre = 1.0f / pre;
  bn[0] = {b[0].real() * inverse_pre, 0.0f};
  float exact = std::abs(bn[0].re);
  for (int j = 1; j <= M; ++j) {
    bn[j] = {b[j].real() * inverse_pre, b[j].imag() * inverse_pre};
    exact += 2.0f * std::sqrt(norm(bn[j]));
  }
  if (!(exact > 0.0f) || !std::isfinite(exact)) return false;
  const float inverse_exact = 1.0f / exact;
  for (int j = 0; j <= M; ++j) bn[j] = inverse_exact * bn[j];
  const float scale = pre * exact;
  if (!std::isfinite(scale)) return false;

  Run<M> kernel;
  const EigenFast eig = min_eigen_fast<M>(bn, options.degeneracy_tolerance, kernel);
  if (!eig.ok) return false;
  out = PisarenkoResult<float>{};
  if (!fit_fast<M>(bn, eig, kernel, options, out)) return false;
  // Undo the normalisation: weights and uniform part scale with b, squares with b².
  for (int k = 0; k < out.count; ++k) out.weight[k] *= scale;
  out.uniform_lambda *= scale;
  out.uniform_density *= scale;
  out.residual_norm2 =
      std::min(out.residual_norm2 * scale * scale, std::numeric_limits<float>::max());
  out.eigen_converged = eig.converged;
  out.scale = scale;
  out.section_excess = eig.scale > 0.0f ? eig.section_excess / eig.scale : 0.0f;
  if (eig.lambda < -options.validity_tolerance * eig.scale) {
    out.status = PixelStatus::invalid_measurement;
  } else if (!eig.converged) {
    out.status = PixelStatus::numerical_failure;
  } else if (out.status == PixelStatus::ok && eig.order < M &&
             out.section_excess > options.merge_evidence) {
    out.status = PixelStatus::merged_returns;
  }
  return true;
}

}  // namespace

PisarenkoResult<float> pisarenko_fast(std::span<const Complex<float>> b,
                                      const PisarenkoOptions<float>& options) noexcept {
  PisarenkoResult<float> out;
  const int n = static_cast<int>(b.size());
  if (n < 2 || n > kMaxSize) {
    out.status = PixelStatus::bad_parameter;
    return out;
  }
  // Validation as pisarenko(); the pre-scale |b0| + 2Σ max(|re|, |im|) never squares a value.
  float pre = 0.0f;
  for (int j = 0; j < n; ++j) {
    const float re = b[j].real();
    const float im = b[j].imag();
    if (!std::isfinite(re) || !std::isfinite(im)) {
      out.status = PixelStatus::invalid_measurement;
      return out;
    }
    pre += (j == 0 ? 1.0f : 2.0f) * std::max(std::abs(re), j == 0 ? 0.0f : std::abs(im));
  }
  if (!(b[0].real() > options.no_signal_level)) {
    out.status = PixelStatus::no_signal;
    return out;
  }
  // Subnormal or overflowing scales: the reference's path (rare; bounded either way).
  const bool usable = pre >= std::numeric_limits<float>::min() * 4.0f && std::isfinite(pre) &&
                      pre <= std::numeric_limits<float>::max() / 4.0f;
  bool done = false;
  if (usable) {
    switch (n - 1) {
      case 1:
        done = estimate<1>(b, pre, options, out);
        break;
      case 2:
        done = estimate<2>(b, pre, options, out);
        break;
      case 3:
        done = estimate<3>(b, pre, options, out);
        break;
      case 4:
        done = estimate<4>(b, pre, options, out);
        break;
      case 5:
        done = estimate<5>(b, pre, options, out);
        break;
      case 6:
        done = estimate<6>(b, pre, options, out);
        break;
      case 7:
        done = estimate<7>(b, pre, options, out);
        break;
      case 8:
        done = estimate<8>(b, pre, options, out);
        break;
      default:
        break;
    }
  }
  return done ? out : pisarenko<float>(b, options);
}

PisarenkoRange<float> pisarenko_range_fast(std::span<const Complex<float>> b,
                                           const PisarenkoRangeOptions& options,
                                           const PisarenkoOptions<float>& estimator) noexcept {
  return pisarenko_range<float>(pisarenko_fast(b, estimator), options);
}

}  // namespace tofpipe::core
