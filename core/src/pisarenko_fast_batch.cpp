// pisarenko_fast() for kPisarenkoBatchLanes pixels of one order m at once (seed 000, Theorem 2,
// Eq. 4; docs/conventions.md Sec. 6, 6a, 6b): one pixel per lane of a GCC vector. Each lane runs
// the per-pixel algorithm of pisarenko_fast.cpp step by step, written on vectors: the same
// normalisation, the same Cybenko–Van Loan bracket (Newton bound with the 10 % back-off, Illinois
// secant, bisection safeguard — every branch a per-lane select, the loop ends when no lane is
// still bracketing), the kernel predictor at the PD end, the closed-form kernel roots with the
// same verification, the Householder least squares of the weights and the Gauss–Newton step with
// the same acceptance rule. Only the common path is in lanes; a lane whose pixel leaves it (not
// positive definite at shift 0, repeated λ_min (order K < m), bracket not converged within
// kLaneBracketIterations, closed-form roots rejected, a weight dropped, returns merged, or an
// unusable scale) is recomputed by the scalar pisarenko_fast() — so the result is the per-pixel
// one up to the rounding of FMA contraction, which GCC applies differently to vector and scalar
// code. Lanes are used for m = 1..3 (the issue-2 target is m = 3); larger m run pixel by pixel.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "tofpipe/core/pisarenko_fast.hpp"

namespace tofpipe::core {
namespace {

constexpr int kLanes = kPisarenkoBatchLanes;
constexpr float kEps = std::numeric_limits<float>::epsilon();
constexpr float kTwoPiF = float(kTwoPi);
/// Bracket iterations before a lane is handed to the scalar path (the scalar bracket needs 6.5
/// Levinson runs on average at m = 3; docs/conventions.md Sec. 6a).
constexpr int kLaneBracketIterations = 32;

typedef float V __attribute__((vector_size(kLanes * sizeof(float))));
typedef int Mask __attribute__((vector_size(kLanes * sizeof(int))));

inline V splat(float x) noexcept {
  return V{} + x;
}
inline bool any(Mask m) noexcept {
  for (int l = 0; l < kLanes; ++l)
    if (m[l]) return true;
  return false;
}
/// std::min(a, b) = (b < a) ? b : a and std::max(a, b) = (a < b) ? b : a, lane-wise (same NaN
/// behaviour as the scalar code).
inline V vmin(V a, V b) noexcept {
  return b < a ? b : a;
}
inline V vmax(V a, V b) noexcept {
  return a < b ? b : a;
}
inline V vsqrt(V x) noexcept {
  V r{};
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(x[l]);
  return r;
}
inline V vabs(V x) noexcept {
  return x < 0.0f ? -x : x;
}
inline Mask vfinite(V x) noexcept {
  return vabs(x) <= std::numeric_limits<float>::max();  // false for ±inf and NaN
}

/// atan2(y, x) in lanes [rad] in [−π, π]: Cephes atanf (S. L. Moshier, Cephes Math Library,
/// atanf.c: reduction by tan(π/8), degree-9 odd polynomial, ≈ 2e-7 relative) on min/max(|x|,
/// |y|) ≤ 1, then the octant. atan2(±0, ±0) = 0. Replaces std::atan2 per lane, which took a
/// quarter of the m = 3 batch time (perf, 2026-12-12).
inline V vatan2(V y, V x) noexcept {
  const V ax = vabs(x);
  const V ay = vabs(y);
  const Mask steep = ay > ax;
  const V big = steep ? ay : ax;
  const V small = steep ? ax : ay;
  V t = big > 0.0f ? small / big : splat(0.0f);
  const Mask upper = t > 0.4142135623730950f;  // tan(π/8)
  t = upper ? (t - 1.0f) / (t + 1.0f) : t;
  const V z = t * t;
  V a = (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z -
         3.33329491539e-1f) *
            z * t +
        t;
  a = upper ? a + 0.78539816339744831f : a;
  a = steep ? 1.57079632679489662f - a : a;
  a = x < 0.0f ? 3.14159265358979324f - a : a;
  return y < 0.0f ? -a : a;
}

/// Complex lanes; the operations are those of pisarenko_fast.cpp's Cx, in the same order.
struct CV {
  V re;
  V im;
};
inline CV operator+(CV a, CV b) noexcept {
  return {a.re + b.re, a.im + b.im};
}
inline CV operator-(CV a, CV b) noexcept {
  return {a.re - b.re, a.im - b.im};
}
inline CV operator*(CV a, CV b) noexcept {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
inline CV operator*(V s, CV a) noexcept {
  return {s * a.re, s * a.im};
}
inline CV conj(CV a) noexcept {
  return {a.re, -a.im};
}
inline V norm(CV a) noexcept {
  return a.re * a.re + a.im * a.im;
}
inline CV divide(CV a, CV b) noexcept {
  const V inv = 1.0f / norm(b);
  return {(a.re * b.re + a.im * b.im) * inv, (a.im * b.re - a.re * b.im) * inv};
}
inline Mask finite(CV a) noexcept {
  return vfinite(a.re) & vfinite(a.im);
}
inline CV select(Mask m, CV a, CV b) noexcept {
  return {m ? a.re : b.re, m ? a.im : b.im};
}

inline V wrap_phase(V phase) noexcept {
  phase = vfinite(phase) ? phase : splat(0.0f);
  phase = phase < 0.0f ? phase + kTwoPiF : phase;
  phase = phase >= kTwoPiF ? phase - kTwoPiF : phase;
  return (phase < 0.0f) | (phase >= kTwoPiF) ? splat(0.0f) : phase;
}

// ---- Levinson–Durbin on B − shift·I, every lane (levinson_run of pisarenko_fast.cpp) ----------

template <int M>
struct LaneRun {
  Mask positive_definite;
  Mask failed_at;  ///< first failing order, −1 where positive definite
  V error[M + 1];  ///< E_k (at a failure: the failing value; later orders harmless)
  V norm2[M + 1];  ///< ‖a^{(k)}‖²
  CV a[M + 1];     ///< order-M predictor (meaningful where positive definite)
};

template <int M>
[[gnu::always_inline]] inline void lane_levinson(const CV* b, V shift, LaneRun<M>& r) noexcept {
  const V one = splat(1.0f);
  r.a[0] = {one, splat(0.0f)};
  for (int k = 1; k <= M; ++k) r.a[k] = {splat(0.0f), splat(0.0f)};
  r.norm2[0] = one;
  V e = b[0].re - shift;
  r.error[0] = e;
  Mask alive = e > 0.0f;
  r.failed_at = alive ? Mask{} - 1 : Mask{};
  e = alive ? e : one;  // failed lanes go on harmlessly
  for (int k = 1; k <= M; ++k) {
    CV delta = b[k];
    for (int l = 1; l < k; ++l) delta = delta + b[k - l] * r.a[l];
    const V minus_inverse = -1.0f / e;
    const CV kappa{delta.re * minus_inverse, delta.im * minus_inverse};
    for (int l = 0, q = k; l <= q; ++l, --q) {
      const CV al = r.a[l];
      const CV aq = r.a[q];
      r.a[l] = al + kappa * conj(aq);
      if (l != q) r.a[q] = aq + kappa * conj(al);
    }
    e *= 1.0f - norm(kappa);
    r.error[k] = e;
    V n2 = splat(0.0f);
    for (int l = 0; l <= k; ++l) n2 += norm(r.a[l]);
    r.norm2[k] = n2;
    const Mask ok = (e > 0.0f) & vfinite(e);
    r.failed_at = alive & ~ok ? Mask{} + k : r.failed_at;
    alive &= ok;
    e = alive ? e : one;
  }
  r.positive_definite = alive;
}

template <int M>
inline void select_run(Mask m, const LaneRun<M>& from, LaneRun<M>& to) noexcept {
  to.positive_definite = m ? from.positive_definite : to.positive_definite;
  to.failed_at = m ? from.failed_at : to.failed_at;
  for (int k = 0; k <= M; ++k) {
    to.error[k] = m ? from.error[k] : to.error[k];
    to.norm2[k] = m ? from.norm2[k] : to.norm2[k];
    to.a[k] = select(m, from.a[k], to.a[k]);
  }
}

template <int M>
inline V newton_upper(const LaneRun<M>& at, V x, V bound) noexcept {
  for (int k = 0; k <= M; ++k) bound = vmin(bound, x + at.error[k] / at.norm2[k]);
  return bound;
}

// ---- kernel roots: closed form (closed_form_roots of pisarenko_fast.cpp) -----------------------

/// Principal square root, lane-wise as complex_sqrt().
inline CV complex_sqrt(CV w) noexcept {
  const V r = vsqrt(norm(w));
  const V t_pos = vsqrt(0.5f * (r + w.re));
  const V t_neg = vsqrt(0.5f * (r - w.re));
  const CV pos{t_pos, w.im / (2.0f * t_pos)};
  V sign_t{};
  for (int l = 0; l < kLanes; ++l) sign_t[l] = std::copysign(t_neg[l], w.im[l]);
  const CV neg{vabs(w.im) / (2.0f * t_neg), sign_t};
  const CV root = select(w.re >= 0.0f, pos, neg);
  return select(r > 0.0f, root, CV{splat(0.0f), splat(0.0f)});
}

struct LaneHorner {
  CV value;
  CV derivative;
  V magnitude_bound;
};

template <int N>
inline LaneHorner evaluate(const CV* c, const V* magnitude, CV z) noexcept {
  CV p = c[N];
  CV dp{splat(0.0f), splat(0.0f)};
  const V az = vsqrt(norm(z));
  V bound = magnitude[N];
  for (int k = N - 1; k >= 0; --k) {
    dp = dp * z + p;
    p = p * z + c[k];
    bound = bound * az + magnitude[k];
  }
  return {p, dp, bound};
}

/// Roots of the monic degree-N polynomial c; returns the lanes where the closed form was accepted
/// (the scalar path would otherwise run Aberth: those lanes fall back).
template <int N>
Mask closed_form_roots(const CV* c, CV* z) noexcept {
  Mask accepted = Mask{} - 1;
  if constexpr (N == 1) {
    z[0] = {-c[0].re, -c[0].im};
    return finite(z[0]);
  } else if constexpr (N == 2) {
    const CV discriminant = c[1] * c[1] - splat(4.0f) * c[0];
    CV root = complex_sqrt(discriminant);
    const Mask flip = c[1].re * root.re + c[1].im * root.im < 0.0f;
    root = select(flip, CV{-root.re, -root.im}, root);
    const CV q = splat(-0.5f) * (c[1] + root);
    accepted &= norm(q) > 0.0f;
    z[0] = q;
    z[1] = divide(c[0], q);
  } else {
    static_assert(N == 3);
    const CV third_c2 = splat(1.0f / 3.0f) * c[2];
    const CV c2_squared = c[2] * c[2];
    const CV p = c[1] - splat(1.0f / 3.0f) * c2_squared;
    const CV q = splat(2.0f / 27.0f) * (c2_squared * c[2]) - third_c2 * c[1] + c[0];
    const CV half_q = splat(0.5f) * q;
    const CV p_third = splat(1.0f / 3.0f) * p;
    const CV discriminant = half_q * half_q + p_third * p_third * p_third;
    CV root = complex_sqrt(discriminant);
    const Mask flip = half_q.re * root.re + half_q.im * root.im > 0.0f;
    root = select(flip, CV{-root.re, -root.im}, root);
    const CV u_cubed = root - half_q;
    const V modulus = vsqrt(norm(u_cubed));
    CV u{splat(0.0f), splat(0.0f)};
    const V third_angle = vatan2(u_cubed.im, u_cubed.re) * (1.0f / 3.0f);
    for (int l = 0; l < kLanes; ++l) {
      if (!(modulus[l] > 0.0f)) continue;
      const float angle = third_angle[l];
      const float radius = std::cbrt(modulus[l]);
      u.re[l] = radius * std::cos(angle);
      u.im[l] = radius * std::sin(angle);
    }
    const CV v =
        select(norm(u) > 0.0f, divide(splat(-1.0f) * p_third, u), CV{splat(0.0f), splat(0.0f)});
    const CV omega{splat(-0.5f), splat(0.86602540378f)};
    const CV omega_bar{splat(-0.5f), splat(-0.86602540378f)};
    z[0] = u + v - third_c2;
    z[1] = omega * u + omega_bar * v - third_c2;
    z[2] = omega_bar * u + omega * v - third_c2;
  }
  V magnitude[N + 1];
  for (int k = 0; k <= N; ++k) magnitude[k] = vsqrt(norm(c[k]));
  CV sum{splat(0.0f), splat(0.0f)};
  for (int i = 0; i < N; ++i) {
    accepted &= finite(z[i]);
    LaneHorner e = evaluate<N>(c, magnitude, z[i]);
    // One Newton step, kept only where it lowers |p| (kPolishSteps = 1).
    const Mask can_step = norm(e.derivative) > 0.0f;
    const CV candidate = z[i] - divide(e.value, e.derivative);
    const LaneHorner at = evaluate<N>(c, magnitude, candidate);
    const Mask take = can_step & (norm(at.value) < norm(e.value));
    z[i] = select(take, candidate, z[i]);
    e.value = select(take, at.value, e.value);
    e.magnitude_bound = take ? at.magnitude_bound : e.magnitude_bound;
    const V loose = 64.0f * float(N) * kEps * e.magnitude_bound;
    accepted &= norm(e.value) <= loose * loose;
    sum = sum + z[i];
  }
  const CV vieta = sum + c[N - 1];
  accepted &= norm(vieta) <= 1e-8f * (1.0f + norm(c[N - 1]));
  return accepted;
}

// ---- Eq. 4 least squares (least_squares of pisarenko_fast.cpp) ---------------------------------

/// Column-major Householder QR least squares, lane-wise, with the scalar rank rule; `dependent`
/// gets the lanes where column c was found dependent (x = 0 there).
template <int Cols, int Rows>
void least_squares(V (&a)[Cols][Rows], V (&y)[Rows], float rank_tolerance, V* x,
                   Mask* dependent) noexcept {
  V diagonal[Cols];
  for (int c = 0; c < Cols; ++c) {
    V norm2 = splat(0.0f);
    for (int r = c; r < Rows; ++r) norm2 += a[c][r] * a[c][r];
    const V length = vsqrt(norm2);
    const Mask nonzero = length != 0.0f;
    const V alpha = a[c][c] > 0.0f ? -length : length;
    const V acc = a[c][c] - alpha;
    a[c][c] = nonzero ? acc : a[c][c];
    const V vtv = norm2 - 2.0f * alpha * (a[c][c] + alpha) + alpha * alpha;
    const Mask reflect = nonzero & (vtv > 0.0f);
    const V two_over_vtv = reflect ? 2.0f / vtv : splat(0.0f);  // 0: leaves columns unchanged
    for (int k = c + 1; k < Cols; ++k) {
      V dot = splat(0.0f);
      for (int r = c; r < Rows; ++r) dot += a[c][r] * a[k][r];
      const V f = two_over_vtv * dot;
      for (int r = c; r < Rows; ++r) a[k][r] = reflect ? a[k][r] - f * a[c][r] : a[k][r];
    }
    V dot = splat(0.0f);
    for (int r = c; r < Rows; ++r) dot += a[c][r] * y[r];
    const V f = two_over_vtv * dot;
    for (int r = c; r < Rows; ++r) y[r] = reflect ? y[r] - f * a[c][r] : y[r];
    diagonal[c] = nonzero ? alpha : splat(0.0f);
  }
  V largest = splat(0.0f);
  for (int c = 0; c < Cols; ++c) largest = vmax(largest, vabs(diagonal[c]));
  for (int c = Cols - 1; c >= 0; --c) {
    dependent[c] = ~(vabs(diagonal[c]) > rank_tolerance * largest);
    V s = y[c];
    for (int k = c + 1; k < Cols; ++k) s -= a[k][c] * x[k];
    x[c] = dependent[c] ? splat(0.0f) : s / diagonal[c];
  }
}

template <int M>
struct LaneReturns {
  V phase[M];
  V weight[M];
  CV unit[M];
};

template <int M>
inline void compare_exchange(LaneReturns<M>& r, int i, int k) noexcept {
  // Swap where phase[k] < phase[i] (i < k): the scalar insertion sort's exchange.
  const Mask swap = r.phase[k] < r.phase[i];
  const V pi = r.phase[i], wi = r.weight[i];
  const CV ui = r.unit[i];
  r.phase[i] = swap ? r.phase[k] : pi;
  r.phase[k] = swap ? pi : r.phase[k];
  r.weight[i] = swap ? r.weight[k] : wi;
  r.weight[k] = swap ? wi : r.weight[k];
  r.unit[i] = select(swap, r.unit[k], ui);
  r.unit[k] = select(swap, ui, r.unit[k]);
}

/// sort_by_phase for M ≤ 3 (insertion sort = this exchange network; equal phases never swap).
template <int M>
inline void sort_by_phase(LaneReturns<M>& r) noexcept {
  if constexpr (M >= 2) compare_exchange(r, 0, 1);
  if constexpr (M >= 3) {
    compare_exchange(r, 1, 2);
    compare_exchange(r, 0, 1);
  }
}

template <int M>
inline void unit_powers(const LaneReturns<M>& r, CV (&e)[M + 1][M]) noexcept {
  for (int k = 0; k < M; ++k) {
    CV power{splat(1.0f), splat(0.0f)};
    for (int j = 0; j <= M; ++j) {
      e[j][k] = power;
      power = power * r.unit[k];
    }
  }
}

template <int M, int First>
V residual_norm2(const CV* b, V b0_sparse, const LaneReturns<M>& r) noexcept {
  CV e[M + 1][M];
  unit_powers<M>(r, e);
  V r2 = splat(0.0f);
  for (int j = First; j <= M; ++j) {
    CV model{splat(0.0f), splat(0.0f)};
    for (int k = 0; k < M; ++k) model = model + r.weight[k] * e[j][k];
    const CV target = j == 0 ? CV{b0_sparse, splat(0.0f)} : b[j];
    r2 += norm(target - model);
  }
  return r2;
}

/// solve_weights' first pass; returns the lanes where every weight was kept (else the scalar path
/// would drop and re-solve: those lanes fall back).
template <int M, int First>
Mask solve_weights(const CV* b, V b0_sparse, V min_weight, LaneReturns<M>& r) noexcept {
  constexpr int kRows = 2 * (M + 1 - First);
  CV e[M + 1][M];
  unit_powers<M>(r, e);
  V a[M][kRows];
  V y[kRows];
  for (int j = First; j <= M; ++j) {
    const int row = 2 * (j - First);
    for (int k = 0; k < M; ++k) {
      a[k][row] = e[j][k].re;
      a[k][row + 1] = e[j][k].im;
    }
    y[row] = j == 0 ? b0_sparse : b[j].re;
    y[row + 1] = j == 0 ? splat(0.0f) : b[j].im;
  }
  V solution[M];
  Mask dependent[M];
  least_squares<M, kRows>(a, y, 64.0f * kEps, solution, dependent);
  Mask kept = Mask{} - 1;
  for (int k = 0; k < M; ++k) {
    kept &= vfinite(solution[k]) & (solution[k] > min_weight) & ~dependent[k];
    r.weight[k] = solution[k];
  }
  return kept;
}

/// refine() of pisarenko_fast.cpp in lanes: each lane stops at its first rejected step.
template <int M, int First>
void refine(const CV* b, V b0_sparse, LaneReturns<M>& r, int iterations, Mask refining,
            V& current) noexcept {
  constexpr int kRows = 2 * (M + 1 - First);
  for (int it = 0; it < iterations; ++it) {
    refining &= current > 0.0f;
    if (!any(refining)) return;
    CV e[M + 1][M];
    unit_powers<M>(r, e);
    V jac[2 * M][kRows];
    V residual[kRows];
    for (int j = First; j <= M; ++j) {
      const int row = 2 * (j - First);
      CV model{splat(0.0f), splat(0.0f)};
      for (int k = 0; k < M; ++k) {
        const CV p = e[j][k];
        model = model + r.weight[k] * p;
        jac[k][row] = -float(j) * r.weight[k] * p.im;
        jac[k][row + 1] = float(j) * r.weight[k] * p.re;
        jac[M + k][row] = p.re;
        jac[M + k][row + 1] = p.im;
      }
      const CV target = j == 0 ? CV{b0_sparse, splat(0.0f)} : b[j];
      residual[row] = target.re - model.re;
      residual[row + 1] = target.im - model.im;
    }
    V step[2 * M];
    Mask dependent[2 * M];
    least_squares<2 * M, kRows>(jac, residual, 64.0f * kEps, step, dependent);
    LaneReturns<M> candidate = r;
    Mask positive = Mask{} - 1;
    for (int k = 0; k < M; ++k) {
      candidate.phase[k] = wrap_phase(r.phase[k] + step[k]);
      for (int l = 0; l < kLanes; ++l) {
        if (!refining[l]) continue;
        candidate.unit[k].re[l] = std::cos(candidate.phase[k][l]);
        candidate.unit[k].im[l] = std::sin(candidate.phase[k][l]);
      }
      candidate.weight[k] = r.weight[k] + step[M + k];
      positive &= candidate.weight[k] > 0.0f;
    }
    const V value = residual_norm2<M, First>(b, b0_sparse, candidate);
    const Mask take = refining & positive & (value < current);
    for (int k = 0; k < M; ++k) {
      r.phase[k] = take ? candidate.phase[k] : r.phase[k];
      r.weight[k] = take ? candidate.weight[k] : r.weight[k];
      r.unit[k] = select(take, candidate.unit[k], r.unit[k]);
    }
    current = take ? value : current;
    refining = take;
  }
}

// ---- one group of lanes
// --------------------------------------------------------------------------

/// Lanes `valid` hold pixels that passed pisarenko_fast()'s validation with the pre-scale `pre`.
/// Writes the lanes it completes to out[l] and returns them; the others need the scalar path.
template <int M, int First>
Mask estimate_lanes(const V (&re)[M + 1], const V (&im)[M + 1], V pre, Mask valid,
                    const PisarenkoOptions<float>& options,
                    PisarenkoResult<float>* const* out) noexcept {
  // Normalisation of estimate(): by the pre-scale, then by the exact scale (≈ 1..1.5).
  CV bn[M + 1];
  const V inverse_pre = 1.0f / pre;
  bn[0] = {re[0] * inverse_pre, splat(0.0f)};
  V exact = vabs(bn[0].re);
  for (int j = 1; j <= M; ++j) {
    bn[j] = {re[j] * inverse_pre, im[j] * inverse_pre};
    exact += 2.0f * vsqrt(norm(bn[j]));
  }
  Mask lanes = valid & (exact > 0.0f) & vfinite(exact);
  const V inverse_exact = 1.0f / exact;
  for (int j = 0; j <= M; ++j) bn[j] = inverse_exact * bn[j];
  const V scale = pre * exact;
  lanes &= vfinite(scale);

  // min_eigen_fast: the eigen scale, the probe at shift 0 (lanes not PD there fall back: the
  // Gershgorin start is the scalar path's rare case).
  V eig_scale = vabs(bn[0].re);
  for (int j = 1; j <= M; ++j) eig_scale += 2.0f * vsqrt(norm(bn[j]));
  lanes &= (eig_scale > 0.0f) & vfinite(eig_scale);
  LaneRun<M> at_lo, at_hi, at_x;
  lane_levinson<M>(bn, splat(0.0f), at_lo);
  lanes &= at_lo.positive_definite;
  if (!any(lanes)) return lanes;
  at_hi = at_lo;
  V lo = splat(0.0f);
  V hi = newton_upper<M>(at_lo, lo, bn[0].re);
  Mask hi_evaluated = Mask{};
  V hi_weight = splat(1.0f);
  const V stop_width = 4.0f * kEps * eig_scale;
  constexpr float kNewtonBackoff = 0.1f;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  V width_history[3] = {splat(kInf), splat(kInf), splat(kInf)};
  Mask active = lanes & (hi - lo > stop_width);
  int it = 0;
  for (; it < kLaneBracketIterations && any(active); ++it) {
    const V x_newton = hi - kNewtonBackoff * (hi - lo);
    V e_lo = at_lo.error[0];
    V e_hi = at_hi.error[0];
    for (int k = 1; k <= M; ++k) {
      const Mask at_k = at_hi.failed_at == k;
      e_lo = at_k ? at_lo.error[k] : e_lo;
      e_hi = at_k ? at_hi.error[k] : e_hi;
    }
    e_hi = hi_weight * e_hi;
    V x_secant = (e_lo - e_hi > 0.0f) ? lo + e_lo * (hi - lo) / (e_lo - e_hi) : 0.5f * (lo + hi);
    x_secant = vmin(x_secant, hi - stop_width);
    const Mask slow = (hi - lo) > 0.5f * width_history[it % 3];
    x_secant = ~((x_secant > lo) & (x_secant < hi)) | slow ? 0.5f * (lo + hi) : x_secant;
    const V x = hi_evaluated ? x_secant : x_newton;
    active &= (x > lo) & (x <= hi);  // the scalar loop's break
    if (!any(active)) break;
    lane_levinson<M>(bn, active ? x : lo, at_x);
    const Mask pd = active & at_x.positive_definite;
    const Mask failed = active & ~at_x.positive_definite;
    // PD: lo = x, at_lo = at_x, Newton bound.
    lo = pd ? x : lo;
    select_run<M>(pd, at_x, at_lo);
    const V new_hi = newton_upper<M>(at_lo, lo, hi);
    const Mask still_evaluated = hi_evaluated & (new_hi >= hi);
    hi_evaluated = pd ? still_evaluated : hi_evaluated;
    hi_weight = pd ? 0.5f * hi_weight : hi_weight;
    hi = pd ? vmax(new_hi, lo) : hi;
    // Not PD: hi = x, at_hi = at_x.
    hi = failed ? x : hi;
    select_run<M>(failed, at_x, at_hi);
    hi_evaluated = failed ? Mask{} - 1 : hi_evaluated;
    hi_weight = failed ? splat(1.0f) : hi_weight;
    width_history[it % 3] = active ? hi - lo : width_history[it % 3];
    active &= hi - lo > stop_width;
  }
  lanes &= ~active;  // still bracketing after kLaneBracketIterations: scalar path
  const V lambda = lo + 0.5f * (hi - lo);
  lanes &= (hi - lo) <= 64.0f * float(M + 1) * kEps * eig_scale;  // not converged: scalar
  const V degeneracy = vmax(options.degeneracy_tolerance * eig_scale, hi - lo);
  for (int k = 0; k < M; ++k) lanes &= ~(at_lo.error[k] / at_lo.norm2[k] <= degeneracy);
  const V section_excess = at_lo.error[M] / at_lo.norm2[M];

  // fit_fast with order M.
  const V uniform_lambda = vfinite(lambda) ? lambda : splat(0.0f);
  const V b0_sparse = bn[0].re - uniform_lambda;
  lanes &= b0_sparse > 0.0f;
  const CV lead = conj(at_lo.a[M]);
  lanes &= (norm(lead) > 0.0f) & vfinite(norm(lead));
  CV coefficient[M + 1];
  for (int j = 0; j <= M; ++j) {
    coefficient[j] = divide(conj(at_lo.a[j]), lead);
    lanes &= finite(coefficient[j]);
  }
  lanes &= norm(coefficient[0]) > 0.0f;
  if (!any(lanes)) return lanes;
  CV root[M];
  lanes &= closed_form_roots<M>(coefficient, root);
  if (!any(lanes)) return lanes;
  LaneReturns<M> r;
  V max_radius_deviation = splat(0.0f);
  for (int k = 0; k < M; ++k) {
    const V radius = vsqrt(norm(root[k]));
    max_radius_deviation = vmax(max_radius_deviation, vabs(radius - 1.0f));
    r.phase[k] = wrap_phase(vatan2(root[k].im, root[k].re));
    lanes &= (radius > 0.0f) & vfinite(radius);  // else the scalar unit from sin/cos: fall back
    r.unit[k] = {root[k].re / radius, root[k].im / radius};
    r.weight[k] = splat(0.0f);
  }
  max_radius_deviation = vfinite(max_radius_deviation) ? max_radius_deviation : splat(0.0f);
  sort_by_phase<M>(r);
  const V min_weight = options.min_relative_weight * b0_sparse;
  lanes &= solve_weights<M, First>(bn, b0_sparse, min_weight, r);
  // A gap below merge_distance would merge (scalar path).
  if constexpr (M > 1) {
    for (int k = 0; k < M; ++k) {
      const int next = (k + 1) % M;
      const V gap = next == 0 ? r.phase[0] + kTwoPiF - r.phase[k] : r.phase[next] - r.phase[k];
      lanes &= ~(gap < options.merge_distance);
    }
  }
  if (!any(lanes)) return lanes;
  V current = residual_norm2<M, First>(bn, b0_sparse, r);
  V norm2 = splat(0.0f);
  for (int j = First; j <= M; ++j) norm2 += j == 0 ? b0_sparse * b0_sparse : norm(bn[j]);
  constexpr float kRoundingResidual = 8.0f * kEps;
  const Mask polish = lanes & (current > kRoundingResidual * kRoundingResidual * norm2);
  refine<M, First>(bn, b0_sparse, r, options.refine_iterations, polish, current);
  sort_by_phase<M>(r);

  V total = splat(0.0f);
  for (int k = 0; k < M; ++k) total += r.weight[k];
  const V final_lambda = First == 1 ? bn[0].re - total : uniform_lambda;
  const V density = First == 1 ? final_lambda / kTwoPiF : uniform_lambda / kTwoPiF;
  const V residual = norm2 > 0.0f ? vsqrt(current / norm2) : splat(0.0f);
  for (int l = 0; l < kLanes; ++l) {
    if (!lanes[l]) continue;
    PisarenkoResult<float>& o = *out[l];
    o = PisarenkoResult<float>{};
    o.order = M;
    o.multiplicity = 1;
    o.roots_converged = true;
    o.count = M;
    for (int k = 0; k < M; ++k) {
      o.phase[k] = r.phase[k][l];
      o.weight[k] = r.weight[k][l] * scale[l];
    }
    o.max_radius_deviation = max_radius_deviation[l];
    o.residual = residual[l];
    o.uniform_lambda = final_lambda[l] * scale[l];
    o.uniform_density = density[l] * scale[l];
    o.residual_norm2 =
        std::min(current[l] * scale[l] * scale[l], std::numeric_limits<float>::max());
    o.eigen_converged = true;
    o.scale = scale[l];
    o.section_excess = section_excess[l] / eig_scale[l];
    o.status = lambda[l] < -options.validity_tolerance * eig_scale[l]
                   ? PixelStatus::invalid_measurement
                   : PixelStatus::ok;
  }
  return lanes;
}

/// pisarenko_fast()'s validation of pixel p: true when the lane path may take it (pre > 0 set).
bool lane_eligible(int m, const std::array<std::span<const float>, kMaxSize>& re,
                   const std::array<std::span<const float>, kMaxSize>& im, std::size_t p,
                   float no_signal_level, float& pre) noexcept {
  pre = 0.0f;
  if (!im[0].empty() && !std::isfinite(im[0][p])) return false;
  for (int j = 0; j <= m; ++j) {
    const float r = re[j][p];
    const float i = j == 0 ? 0.0f : im[j][p];
    if (!std::isfinite(r) || !std::isfinite(i)) return false;
    pre += (j == 0 ? 1.0f : 2.0f) * std::max(std::abs(r), j == 0 ? 0.0f : std::abs(i));
  }
  if (!(re[0][p] > no_signal_level)) return false;
  return pre >= std::numeric_limits<float>::min() * 4.0f && std::isfinite(pre) &&
         pre <= std::numeric_limits<float>::max() / 4.0f;
}

PisarenkoResult<float> scalar_pixel(int m, const std::array<std::span<const float>, kMaxSize>& re,
                                    const std::array<std::span<const float>, kMaxSize>& im,
                                    std::size_t p,
                                    const PisarenkoOptions<float>& options) noexcept {
  std::array<Complex<float>, kMaxSize> b{};
  b[0] = {re[0][p], im[0].empty() ? 0.0f : im[0][p]};
  for (int j = 1; j <= m; ++j) b[j] = {re[j][p], im[j][p]};
  return pisarenko_fast(std::span<const Complex<float>>(b.data(), m + 1), options);
}

template <int M, int First>
int batch_order(const std::array<std::span<const float>, kMaxSize>& re,
                const std::array<std::span<const float>, kMaxSize>& im,
                std::span<PisarenkoResult<float>> out,
                const PisarenkoOptions<float>& options) noexcept {
  int scalar = 0;
  const std::size_t n = out.size();
  for (std::size_t first = 0; first < n; first += kLanes) {
    const int lanes = static_cast<int>(std::min<std::size_t>(kLanes, n - first));
    V lre[M + 1], lim[M + 1];
    V pre = splat(1.0f);
    Mask valid = Mask{};
    PisarenkoResult<float>* target[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      target[l] = &out[first + std::min(l, lanes - 1)];
      // Padding and ineligible lanes: the identity (B = I, λ = 1: no lane work is wasted on it
      // and the lane's result is never written).
      for (int j = 0; j <= M; ++j) {
        lre[j][l] = j == 0 ? 1.0f : 0.0f;
        lim[j][l] = 0.0f;
      }
      if (l >= lanes) continue;
      const std::size_t p = first + l;
      float pixel_pre = 0.0f;
      if (!lane_eligible(M, re, im, p, options.no_signal_level, pixel_pre)) continue;
      valid[l] = -1;
      pre[l] = pixel_pre;
      for (int j = 0; j <= M; ++j) {
        lre[j][l] = re[j][p];
        lim[j][l] = j == 0 ? 0.0f : im[j][p];
      }
    }
    const Mask done = estimate_lanes<M, First>(lre, lim, pre, valid, options, target);
    for (int l = 0; l < lanes; ++l) {
      if (done[l]) continue;
      out[first + l] = scalar_pixel(M, re, im, first + l, options);
      ++scalar;
    }
  }
  return scalar;
}

template <int M>
int batch_order(const std::array<std::span<const float>, kMaxSize>& re,
                const std::array<std::span<const float>, kMaxSize>& im,
                std::span<PisarenkoResult<float>> out,
                const PisarenkoOptions<float>& options) noexcept {
  return options.free_uniform ? batch_order<M, 1>(re, im, out, options)
                              : batch_order<M, 0>(re, im, out, options);
}

}  // namespace

int pisarenko_fast_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                         const std::array<std::span<const float>, kMaxSize>& im,
                         std::span<PisarenkoResult<float>> out,
                         const PisarenkoOptions<float>& estimator) noexcept {
  const std::size_t n = out.size();
  if (m < 1 || m > kMaxOrder) {
    for (auto& o : out) {
      o = PisarenkoResult<float>{};
      o.status = PixelStatus::bad_parameter;
    }
    return 0;
  }
  for (int j = 0; j <= m; ++j)
    if (re[j].size() < n || (j > 0 && im[j].size() < n)) return -1;
  if (!im[0].empty() && im[0].size() < n) return -1;
  switch (m) {
    case 1:
      return batch_order<1>(re, im, out, estimator);
    case 2:
      return batch_order<2>(re, im, out, estimator);
    case 3:
      return batch_order<3>(re, im, out, estimator);
    default:
      break;
  }
  for (std::size_t p = 0; p < n; ++p) out[p] = scalar_pixel(m, re, im, p, estimator);
  return static_cast<int>(n);
}

int pisarenko_range_fast_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                               const std::array<std::span<const float>, kMaxSize>& im,
                               std::span<PisarenkoResult<float>> fits,
                               std::span<PisarenkoRange<float>> out,
                               const PisarenkoRangeOptions& options,
                               const PisarenkoOptions<float>& estimator) noexcept {
  if (fits.size() < out.size()) return -1;
  const std::span<PisarenkoResult<float>> used = fits.first(out.size());
  const int scalar = pisarenko_fast_batch(m, re, im, used, estimator);
  if (scalar < 0) return scalar;
  for (std::size_t p = 0; p < out.size(); ++p) out[p] = pisarenko_range<float>(used[p], options);
  return scalar;
}

}  // namespace tofpipe::core
