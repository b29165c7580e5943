// MESE density, dense frame evaluation and analytic cumulative density (seed 000, Theorem 1).
#include "tofpipe/core/mese.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "tofpipe/core/polynomial.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

template <class T>
bool all_finite(std::span<const Complex<T>> v) noexcept {
  for (const auto& x : v)
    if (!std::isfinite(x.real()) || !std::isfinite(x.imag())) return false;
  return true;
}

/// Model whose density is the constant `density` [units of b / rad] (m = 0: D̃ = p₀² = 1).
template <class T>
MeseModel<T> constant_model(T density, PixelStatus status) noexcept {
  MeseModel<T> model;
  model.m = 0;
  model.status = status;
  model.q[0] = Complex<T>(1);
  model.p[0] = Complex<T>(1);
  model.cos_coeff[0] = 1;
  model.scale = density;  // h = scale / D = density
  model.total_mass = density * T(kTwoPi);
  return model;
}

/// Float hot path of mese_prepare: the same Levinson–Durbin recursion as toeplitz.hpp's
/// `levinson` (κ_k = −Δ_k / E_{k−1}, a ← [a; 0] + κ [0; J conj(a)], E_k = E_{k−1}(1 − |κ_k|²),
/// same early stop) and the same autocorrelation, in split real/imaginary arrays with the complex
/// products written out: std::complex's operator* checks for NaN/inf and calls __mulsc3, which
/// made the generic path cost ≈ 0.2 µs per pixel at m = 4 (docs/core-methods.md). Only q and the
/// trig coefficients of D are produced (no reflection/error/norm tables), so nothing else is
/// written. The inputs are finite and b₀ > 0 (checked by the caller), so the hand-written
/// products agree with std::complex to rounding. The recursion runs on b / b₀ (mese.hpp: scale
/// invariance), so E starts at 1 and nothing depends on the magnitude of b.
template <int M>
MeseModel<float> prepare_float_lean(std::span<const Complex<float>> b) noexcept {
  constexpr int m = M;  // compile-time order: every loop below unrolls
  const float b0 = b[0].real();
  std::array<float, kMaxSize> br{};
  std::array<float, kMaxSize> bi{};
  br[0] = 1;
  for (int j = 1; j <= m; ++j) {
    // A quotient, not a product with 1/b₀: 1/b₀ overflows for a subnormal b₀.
    br[j] = b[j].real() / b0;
    bi[j] = b[j].imag() / b0;
  }
  std::array<float, kMaxSize> ar{};
  std::array<float, kMaxSize> ai{};
  ar[0] = 1;
  float error = 1;
  for (int k = 1; k <= m; ++k) {
    // Δ_k = Σ_{l=0}^{k−1} b_{k−l} a_l (a_0 = 1).
    float dr = br[k];
    float di = bi[k];
    for (int l = 1; l < k; ++l) {
      dr += br[k - l] * ar[l] - bi[k - l] * ai[l];
      di += br[k - l] * ai[l] + bi[k - l] * ar[l];
    }
    const float inv = 1.0f / error;
    const float kr = -dr * inv;
    const float ki = -di * inv;
    ar[k] = 0;
    ai[k] = 0;
    for (int l = 0, r = k; l <= r; ++l, --r) {
      const float alr = ar[l], ali = ai[l], arr = ar[r], ari = ai[r];
      // a_l += κ conj(a_r), a_r += κ conj(a_l)
      ar[l] = alr + kr * arr + ki * ari;
      ai[l] = ali + ki * arr - kr * ari;
      if (l != r) {
        ar[r] = arr + kr * alr + ki * ali;
        ai[r] = ari + ki * alr - kr * ali;
      }
    }
    error *= 1.0f - (kr * kr + ki * ki);
    if (!(error > 0.0f) || !std::isfinite(error))
      return constant_model<float>(b0 / float(kTwoPi), PixelStatus::invalid_measurement);
  }
  const float inv_error = 1.0f / error;
  MeseModel<float> model;
  model.m = m;
  model.status = PixelStatus::ok;
  std::array<float, kMaxSize> pr{};
  std::array<float, kMaxSize> pi{};
  for (int k = 0; k <= m; ++k) {
    pr[k] = ar[k] * inv_error;
    pi[k] = k == 0 ? 0.0f : ai[k] * inv_error;  // p₀ = 1/Ẽ_m is real
  }
  bool finite = true;
  for (int k = 0; k <= m; ++k) {
    // q = p / b₀ must be representable too (it is not when b₀ is far below 1/p).
    finite &= std::isfinite(pr[k]) & std::isfinite(pi[k]) & std::isfinite(pr[k] / b0) &
              std::isfinite(pi[k] / b0);
  }
  if (!finite || !(pr[0] > 0.0f))
    return constant_model<float>(b0 / float(kTwoPi), PixelStatus::invalid_measurement);
  for (int k = 0; k <= m; ++k) {
    model.p[k] = Complex<float>(pr[k], pi[k]);
    model.q[k] = Complex<float>(pr[k] / b0, pi[k] / b0);
  }
  model.scale = b0 * (pr[0] / float(kTwoPi));
  model.total_mass = b0;
  // r_l = Σ_k p_{k+l} conj(p_k); D̃ = r₀ + 2 Re Σ r_l e^{−ilφ}.
  for (int l = 0; l <= m; ++l) {
    float rr = 0;
    float ri = 0;
    for (int k = 0; k + l <= m; ++k) {
      rr += pr[k + l] * pr[k] + pi[k + l] * pi[k];
      ri += pi[k + l] * pr[k] - pr[k + l] * pi[k];
    }
    model.cos_coeff[l] = l == 0 ? rr : 2.0f * rr;
    model.sin_coeff[l] = l == 0 ? 0.0f : 2.0f * ri;
  }
  return model;
}

}  // namespace

template <class T>
MeseModel<T> mese_prepare(std::span<const Complex<T>> b) noexcept {
  const int m = static_cast<int>(b.size()) - 1;
  if (m < 1 || m > kMaxOrder) return constant_model<T>(0, PixelStatus::bad_parameter);
  const T b0 = b[0].real();
  if (!all_finite(b) || !(b0 > 0)) return constant_model<T>(0, PixelStatus::no_signal);
  if constexpr (std::is_same_v<T, float>) {
    switch (m) {
      case 1:
        return prepare_float_lean<1>(b);
      case 2:
        return prepare_float_lean<2>(b);
      case 3:
        return prepare_float_lean<3>(b);
      case 4:
        return prepare_float_lean<4>(b);
      case 5:
        return prepare_float_lean<5>(b);
      case 6:
        return prepare_float_lean<6>(b);
      case 7:
        return prepare_float_lean<7>(b);
      default:
        return prepare_float_lean<8>(b);  // m ≤ kMaxOrder checked above
    }
  }
  // The normalised moments b / b₀ (mese.hpp: scale invariance).
  std::array<Complex<T>, kMaxSize> normalised{};
  normalised[0] = Complex<T>(1);
  for (int j = 1; j <= m; ++j) normalised[j] = Complex<T>(b[j].real() / b0, b[j].imag() / b0);
  const Levinson<T> lev = levinson<T>(std::span<const Complex<T>>(normalised.data(), m + 1));
  bool finite = lev.positive_definite && lev.q[0].real() > 0;
  for (int k = 0; finite && k <= m; ++k)
    finite = std::isfinite(lev.q[k].real()) && std::isfinite(lev.q[k].imag()) &&
             std::isfinite(lev.q[k].real() / b0) && std::isfinite(lev.q[k].imag() / b0);
  if (!finite) {
    // Bounded fallback: the uniform density with the measured total mass.
    return constant_model<T>(b0 / T(kTwoPi), PixelStatus::invalid_measurement);
  }
  MeseModel<T> model;
  model.m = m;
  model.status = PixelStatus::ok;
  for (int k = 0; k <= m; ++k) model.p[k] = lev.q[k];
  model.p[0] = Complex<T>(lev.q[0].real(), 0);  // p₀ = 1/Ẽ_m is real
  for (int k = 0; k <= m; ++k)
    model.q[k] = Complex<T>(model.p[k].real() / b0, model.p[k].imag() / b0);
  model.scale = b0 * (model.p[0].real() / T(kTwoPi));
  model.total_mass = b0;
  // Autocorrelation r_l = Σ_k p_{k+l} conj(p_k); D̃ = r₀ + 2 Re Σ r_l e^{−ilφ}.
  for (int l = 0; l <= m; ++l) {
    Complex<T> r(0);
    for (int k = 0; k + l <= m; ++k) r += model.p[k + l] * std::conj(model.p[k]);
    model.cos_coeff[l] = l == 0 ? r.real() : T(2) * r.real();
    model.sin_coeff[l] = l == 0 ? T(0) : T(2) * r.imag();
  }
  return model;
}

template <class T>
MeseModel<T> mese_prepare_biased(std::span<const Complex<T>> b, T relative_epsilon) noexcept {
  const int m = static_cast<int>(b.size()) - 1;
  if (m < 1 || m > kMaxOrder) return mese_prepare<T>(b);
  if (!all_finite(b) || !(b[0].real() > 0)) return mese_prepare<T>(b);
  std::array<Complex<T>, kMaxSize> copy{};
  for (int j = 0; j <= m; ++j) copy[j] = b[j];
  const BiasResult<T> result =
      bias<T>(std::span<Complex<T>>(copy.data(), m + 1), relative_epsilon, BiasMode::raise_b0);
  MeseModel<T> model = mese_prepare<T>(std::span<const Complex<T>>(copy.data(), m + 1));
  if (result.changed && model.status == PixelStatus::ok) model.status = PixelStatus::biased;
  return model;
}

template <class T>
T mese_denominator(const MeseModel<T>& model, T phase_rad) noexcept {
  // P(w) = Σ p_k w^k at w = e^{−iφ}, by Horner from the top coefficient.
  const Complex<T> w(std::cos(phase_rad), -std::sin(phase_rad));
  Complex<T> p = model.p[model.m];
  for (int k = model.m - 1; k >= 0; --k) p = p * w + model.p[k];
  return std::norm(p);
}

template <class T>
T mese_density(const MeseModel<T>& model, T phase_rad) noexcept {
  const T d = mese_denominator(model, phase_rad);
  // D̃ > 0 for positive-definite B; the floor keeps a rounding-level D̃ from producing inf, and
  // the clamp a density beyond the range of T (b₀ near the top of the range, a very sharp peak).
  const T floor =
      model.cos_coeff[0] * std::numeric_limits<T>::epsilon() * std::numeric_limits<T>::epsilon();
  return std::min(model.scale / std::max(d, floor), std::numeric_limits<T>::max());
}

// ---- Dense frame evaluation --------------------------------------------------------------------

template <class T>
MeseFrameEvaluator<T>::MeseFrameEvaluator(int sample_count) {
  if (sample_count < 2)
    throw std::invalid_argument("MeseFrameEvaluator: sample_count must be >= 2, got " +
                                std::to_string(sample_count));
  sample_count_ = sample_count;
  half_ = sample_count / 2;
  stride_ = (half_ + 1 + 15) / 16 * 16;
  cos_.assign(static_cast<std::size_t>(stride_) * kMaxOrder, T(0));
  sin_.assign(static_cast<std::size_t>(stride_) * kMaxOrder, T(0));
  for (int k = 1; k <= kMaxOrder; ++k) {
    for (int n = 0; n <= half_; ++n) {
      // Reduce k·n modulo N in integers so the table is exact to rounding for every k.
      const long long kn = static_cast<long long>(k) * n % sample_count;
      const double angle = kTwoPi * static_cast<double>(kn) / sample_count;
      cos_[static_cast<std::size_t>(k - 1) * stride_ + n] = static_cast<T>(std::cos(angle));
      sin_[static_cast<std::size_t>(k - 1) * stride_ + n] = static_cast<T>(std::sin(angle));
    }
  }
}

template <class T>
T MeseFrameEvaluator<T>::phase(int n) const noexcept {
  return static_cast<T>(kTwoPi * n / sample_count_);
}

namespace {

/// The kernel for a compile-time order M, so the k loop unrolls and the n loop vectorizes.
/// C(φ_n) = c₀ + Σ c_k cos kφ_n, S(φ_n) = Σ s_k sin kφ_n; D(φ_n) = C + S, D(2π − φ_n) = C − S.
template <int M, class T>
void frame_kernel(const MeseModel<T>& model, const T* __restrict cos_table,
                  const T* __restrict sin_table, int stride, int sample_count, int half,
                  T* __restrict out) noexcept {
  std::array<T, M + 1> cc{};
  std::array<T, M + 1> sc{};
  for (int k = 0; k <= M; ++k) {
    cc[k] = model.cos_coeff[k];
    sc[k] = model.sin_coeff[k];
  }
  const T scale = model.scale;
  const T floor = cc[0] * T(16) * std::numeric_limits<T>::epsilon();
  const int pairs = (sample_count - 1) / 2;  // n = 1..pairs pair with N − n
  // Chunked so the mirrored half is written forward from a small stack buffer.
  constexpr int kChunk = 128;
  for (int start = 1; start <= pairs; start += kChunk) {
    const int count = std::min(kChunk, pairs - start + 1);
    alignas(64) std::array<T, kChunk> mirrored;
    for (int i = 0; i < count; ++i) {
      const int n = start + i;
      T c = cc[0];
      T s = 0;
      for (int k = 1; k <= M; ++k) {
        c += cc[k] * cos_table[(k - 1) * stride + n];
        s += sc[k] * sin_table[(k - 1) * stride + n];
      }
      out[n] = scale / std::max(c + s, floor);
      mirrored[i] = scale / std::max(c - s, floor);
    }
    // φ_{N−n} for n = start..start+count−1 lands at indices N−start down to N−start−count+1.
    T* dst = out + (sample_count - start - count + 1);
    for (int i = 0; i < count; ++i) dst[i] = mirrored[count - 1 - i];
  }
  // n = 0 and (N even) n = N/2 have no partner.
  auto direct = [&](int n) {
    T c = cc[0];
    T s = 0;
    for (int k = 1; k <= M; ++k) {
      c += cc[k] * cos_table[(k - 1) * stride + n];
      s += sc[k] * sin_table[(k - 1) * stride + n];
    }
    out[n] = scale / std::max(c + s, floor);
  };
  direct(0);
  if (sample_count % 2 == 0) direct(half);
}

template <class T>
void frame_dispatch(const MeseModel<T>& model, const T* cos_table, const T* sin_table, int stride,
                    int sample_count, int half, T* out) noexcept {
  switch (model.m) {
#define TOFPIPE_MESE_CASE(M)                                                          \
  case M:                                                                             \
    frame_kernel<M, T>(model, cos_table, sin_table, stride, sample_count, half, out); \
    break;
    TOFPIPE_MESE_CASE(0)
    TOFPIPE_MESE_CASE(1)
    TOFPIPE_MESE_CASE(2)
    TOFPIPE_MESE_CASE(3)
    TOFPIPE_MESE_CASE(4)
    TOFPIPE_MESE_CASE(5)
    TOFPIPE_MESE_CASE(6)
    TOFPIPE_MESE_CASE(7)
    TOFPIPE_MESE_CASE(8)
#undef TOFPIPE_MESE_CASE
    default:
      for (int n = 0; n < sample_count; ++n) out[n] = 0;
  }
}

}  // namespace

template <class T>
bool MeseFrameEvaluator<T>::evaluate(const MeseModel<T>& model,
                                     std::span<T> density) const noexcept {
  if (static_cast<int>(density.size()) != sample_count_ || model.m < 0 || model.m > kMaxOrder)
    return false;
  frame_dispatch(model, cos_.data(), sin_.data(), stride_, sample_count_, half_, density.data());
  return true;
}

template <class T>
bool MeseFrameEvaluator<T>::evaluate_batch(std::span<const MeseModel<T>> models,
                                           std::span<T> densities) const noexcept {
  if (densities.size() != models.size() * static_cast<std::size_t>(sample_count_)) return false;
  for (const auto& model : models)
    if (model.m < 0 || model.m > kMaxOrder) return false;
  T* out = densities.data();
  for (const auto& model : models) {
    frame_dispatch(model, cos_.data(), sin_.data(), stride_, sample_count_, half_, out);
    out += sample_count_;
  }
  return true;
}

// ---- Analytic cumulative density
// -----------------------------------------------------------------

namespace {
using Cd = Complex<double>;

MeseCumulative uniform_cumulative(double density, PixelStatus status) noexcept {
  MeseCumulative c;
  c.order = 0;
  c.status = status;
  c.scale = 1;
  c.linear = density;
  c.uniform_density = density;
  return c;
}

/// log(1 − u) for |u| < 1 (principal branch; 1 − u has positive real part).
Cd log_one_minus(Cd u) noexcept {
  return std::log(Cd(1.0 - u.real(), -u.imag()));
}

using Cl = Complex<long double>;

/// Levinson–Durbin in long double: q = B⁻¹ e₀ for B = (b_{j−k}). Only the cumulative's residues
/// need this precision (see mese.hpp); the hot paths use toeplitz.hpp's levinson. Returns false if
/// B is not positive definite (some |κ_k| ≥ 1).
bool levinson_extended(std::span<const Complex<double>> b, std::array<Cl, kMaxSize>& q) noexcept {
  const int m = static_cast<int>(b.size()) - 1;
  std::array<Cl, kMaxSize> a{};
  std::array<Cl, kMaxSize> next{};
  a[0] = 1;
  long double error = b[0].real();
  if (!(error > 0)) return false;
  for (int k = 1; k <= m; ++k) {
    // γ = row k of B_{k+1} times [a; 0]; κ = −γ/E zeroes it (B J conj(a) = E e_last).
    Cl gamma = 0;
    for (int i = 0; i < k; ++i) gamma += Cl(b[k - i]) * a[i];
    const Cl kappa = -gamma / error;
    const long double shrink = 1.0L - std::norm(kappa);
    if (!(shrink > 0)) return false;
    for (int i = 0; i <= k; ++i) next[i] = (i < k ? a[i] : Cl(0)) + kappa * std::conj(a[k - i]);
    a = next;
    error *= shrink;
  }
  for (int k = 0; k <= m; ++k) q[k] = a[k] / error;
  return true;
}

}  // namespace

MeseCumulative mese_cumulative_prepare(std::span<const Complex<double>> b) noexcept {
  const int m = static_cast<int>(b.size()) - 1;
  if (m < 1 || m > kMaxOrder) return uniform_cumulative(0, PixelStatus::bad_parameter);
  const double b0 = b[0].real();
  if (!all_finite(b) || !(b0 > 0)) return uniform_cumulative(0, PixelStatus::no_signal);
  const double uniform = b0 / kTwoPi;
  std::array<Cl, kMaxSize> q{};
  if (!levinson_extended(b, q))
    return uniform_cumulative(uniform, PixelStatus::invalid_measurement);
  const long double q0 = q[0].real();
  // Trailing q_k that vanish (to rounding) lower the degree: their roots sit at 0 and cancel
  // against the numerator z^{m−1}.
  long double qsum = 0;
  for (int k = 0; k <= m; ++k) qsum += std::abs(q[k]);
  int d = m;
  while (d > 0 && std::abs(q[d]) <= 1e-16L * qsum) --d;
  MeseCumulative c;
  c.status = PixelStatus::ok;
  c.uniform_density = uniform;
  c.scale = static_cast<double>(q0 / static_cast<long double>(kTwoPi));
  if (d == 0) {
    c.order = 0;
    c.linear = static_cast<double>(1.0L / (q0 * q0));
    return c;
  }
  // Roots of Σ_{k≤d} q_k z^{d−k} (coefficient of z^j is q_{d−j}): double Aberth, long double
  // Newton.
  std::array<Cl, kMaxSize> coeffs{};
  std::array<Cd, kMaxSize> coeffs_double{};
  for (int j = 0; j <= d; ++j) {
    coeffs[j] = q[d - j];
    coeffs_double[j] =
        Cd(static_cast<double>(q[d - j].real()), static_cast<double>(q[d - j].imag()));
  }
  std::array<Cd, kMaxPolynomialDegree> roots_double{};
  const int found = polynomial_roots<double>(std::span<const Cd>(coeffs_double.data(), d + 1),
                                             std::span(roots_double));
  if (found != d) return uniform_cumulative(uniform, PixelStatus::numerical_failure);
  std::array<Cl, kMaxOrder> roots{};
  for (int k = 0; k < d; ++k) {
    roots[k] = Cl(roots_double[k].real(), roots_double[k].imag());
    for (int it = 0; it < 3; ++it) {
      Cl p = coeffs[d];
      Cl dp = 0;
      for (int j = d - 1; j >= 0; --j) {
        dp = dp * roots[k] + p;
        p = p * roots[k] + coeffs[j];
      }
      if (std::abs(dp) > 0) roots[k] -= p / dp;
    }
    if (!(std::abs(roots[k]) < 1.0L) || !std::isfinite(static_cast<double>(roots[k].real())) ||
        !std::isfinite(static_cast<double>(roots[k].imag())))
      return uniform_cumulative(uniform, PixelStatus::numerical_failure);
  }
  // R_k = w_k^{d−1} / (q₀² Π_{j≠k}(w_k − w_j) Π_j (1 − conj(w_j) w_k)).
  long double linear = 0;
  for (int k = 0; k < d; ++k) {
    Cl num = 1;
    for (int j = 0; j < d - 1; ++j) num *= roots[k];
    Cl den = q0 * q0;
    for (int j = 0; j < d; ++j) {
      if (j != k) den *= roots[k] - roots[j];
      den *= 1.0L - std::conj(roots[j]) * roots[k];
    }
    const Cl r = num / den;
    const Cd rd(static_cast<double>(r.real()), static_cast<double>(r.imag()));
    if (!std::isfinite(rd.real()) || !std::isfinite(rd.imag()))
      return uniform_cumulative(uniform, PixelStatus::numerical_failure);
    c.pole[k] = Cd(static_cast<double>(roots[k].real()), static_cast<double>(roots[k].imag()));
    c.residue[k] = rd;
    c.log_at_zero[k] = log_one_minus(c.pole[k]);
    linear += r.real();
  }
  c.order = d;
  c.linear = static_cast<double>(linear);
  return c;
}

namespace {
double cumulative_in_turn(const MeseCumulative& c, double phi) noexcept {
  const Cd rotation(std::cos(phi), -std::sin(phi));  // e^{−iφ}
  double acc = c.linear * phi;
  for (int k = 0; k < c.order; ++k) {
    const Cd x = log_one_minus(c.pole[k] * rotation) - c.log_at_zero[k];
    acc += 2.0 * (c.residue[k] * x).imag();
  }
  return c.scale * acc;
}
}  // namespace

double mese_total_mass(const MeseCumulative& c) noexcept {
  return c.scale * c.linear * kTwoPi;
}

double mese_cumulative(const MeseCumulative& c, double phase_rad) noexcept {
  if (!std::isfinite(phase_rad)) return 0;
  const double turns = std::floor(phase_rad / kTwoPi);
  const double reduced = phase_rad - turns * kTwoPi;
  const double total = mese_total_mass(c);
  // Clamp: rounding near a sharp peak must not make H leave [0, total].
  const double h = std::clamp(cumulative_in_turn(c, reduced), 0.0, total);
  return turns * total + h;
}

bool mese_cumulative_frame(const MeseCumulative& c, std::span<double> mass) noexcept {
  const int n = static_cast<int>(mass.size());
  if (n < 1) return false;
  double previous = 0;
  const double total = mese_total_mass(c);
  for (int i = 0; i < n; ++i) {
    const double next = i + 1 == n ? total : mese_cumulative(c, kTwoPi * (i + 1) / n);
    mass[i] = std::max(next - previous, 0.0);
    previous = std::max(previous, next);
  }
  return true;
}

namespace {

/// mese_prepare_batch's SIMD width: pixels per pass (lanes of a GCC vector).
inline constexpr int kPrepareLanes = 16;
typedef float PrepareVector __attribute__((vector_size(kPrepareLanes * sizeof(float))));
typedef int PrepareMask __attribute__((vector_size(kPrepareLanes * sizeof(int))));

/// prepare_float_lean for kPrepareLanes pixels at once (one pixel per lane; the same operations in
/// the same order, so each lane equals the per-pixel result). A lane that fails (not finite,
/// b₀ ≤ 0, an error E_k ≤ 0) keeps computing harmless values and gets mese_prepare's status.
template <int M>
void prepare_lanes(const std::array<std::span<const float>, kMaxSize>& re,
                   const std::array<std::span<const float>, kMaxSize>& im, std::size_t first,
                   int lanes, float relative_shift, std::uint8_t* shifted_positive,
                   MeseModel<float>* out) noexcept {
  using V = PrepareVector;
  std::array<V, M + 1> br, bi;
  for (int j = 0; j <= M; ++j) {
    alignas(64) std::array<float, kPrepareLanes> r{}, i{};
    for (int l = 0; l < lanes; ++l) {
      r[l] = re[j][first + l];
      i[l] = j == 0 || im[j].empty() ? 0.0f : im[j][first + l];
    }
    if (j == 0)
      for (int l = lanes; l < kPrepareLanes; ++l) r[l] = 1;  // padding: a valid uniform pixel
    std::memcpy(&br[j], r.data(), sizeof(V));
    std::memcpy(&bi[j], i.data(), sizeof(V));
  }
  const V zero = br[0] * 0.0f;
  const V raw_b0 = br[0];
  // Finite inputs (x − x is 0 only for finite x) and b₀ > 0, as mese_prepare checks.
  PrepareMask finite = (br[0] - br[0]) == 0.0f;
  for (int j = 1; j <= M; ++j) finite &= ((br[j] - br[j]) == 0.0f) & ((bi[j] - bi[j]) == 0.0f);
  const PrepareMask signal = finite & (br[0] > 0.0f);
  // Normalise by b₀ as prepare_float_lean does (quotients; lanes without signal divide by 1).
  const V b0 = signal ? br[0] : zero + 1.0f;
  for (int j = 1; j <= M; ++j) {
    br[j] = br[j] / b0;
    bi[j] = bi[j] / b0;
  }
  br[0] = zero + 1.0f;
  // Levinson–Durbin on the lanes with b₀ replaced by e0 (B − (b₀ − e0)·I); returns the lanes
  // where every prediction error stayed positive and finite.
  auto levinson = [&](V e0, std::array<V, M + 1>& ar, std::array<V, M + 1>& ai, V& error) noexcept {
    for (int k = 0; k <= M; ++k) {
      ar[k] = zero;
      ai[k] = zero;
    }
    ar[0] = zero + 1.0f;
    PrepareMask positive = signal & (e0 > 0.0f);
    error = positive ? e0 : zero + 1.0f;
    for (int k = 1; k <= M; ++k) {
      V dr = br[k];
      V di = bi[k];
      for (int l = 1; l < k; ++l) {
        dr += br[k - l] * ar[l] - bi[k - l] * ai[l];
        di += br[k - l] * ai[l] + bi[k - l] * ar[l];
      }
      const V inv = 1.0f / error;
      const V kr = -dr * inv;
      const V ki = -di * inv;
      for (int l = 0, r = k; l <= r; ++l, --r) {
        const V alr = ar[l], ali = ai[l], arr = ar[r], ari = ai[r];
        ar[l] = alr + kr * arr + ki * ari;
        ai[l] = ali + ki * arr - kr * ari;
        if (l != r) {
          ar[r] = arr + kr * alr + ki * ali;
          ai[r] = ari + ki * alr - kr * ali;
        }
      }
      error *= 1.0f - (kr * kr + ki * ki);
      positive &= (error > 0.0f) & ((error - error) == 0.0f);
      error = positive ? error : zero + 1.0f;  // failed lanes go on harmlessly
    }
    return positive;
  };
  std::array<V, M + 1> ar, ai;
  V error;
  const PrepareMask positive = levinson(br[0], ar, ai, error);
  if (shifted_positive != nullptr) {
    std::array<V, M + 1> sr, si;
    V shifted_error;
    // B̃ − ε·I: the shift relative to b̃₀ = 1.
    const PrepareMask shifted = levinson(br[0] - relative_shift * br[0], sr, si, shifted_error);
    for (int l = 0; l < lanes; ++l) shifted_positive[l] = shifted[l] != 0 ? 1 : 0;
  }
  const V inv_error = 1.0f / error;
  std::array<V, M + 1> qr, qi, ur, ui;  // p (= q of b / b₀) and q = p / b₀
  PrepareMask q_ok = positive;
  for (int k = 0; k <= M; ++k) {
    qr[k] = ar[k] * inv_error;
    qi[k] = k == 0 ? zero : ai[k] * inv_error;
    ur[k] = qr[k] / b0;
    ui[k] = qi[k] / b0;
    q_ok &= ((qr[k] - qr[k]) == 0.0f) & ((qi[k] - qi[k]) == 0.0f);
    q_ok &= ((ur[k] - ur[k]) == 0.0f) & ((ui[k] - ui[k]) == 0.0f);
  }
  q_ok &= qr[0] > 0.0f;
  std::array<V, M + 1> cosc, sinc;
  for (int l = 0; l <= M; ++l) {
    V rr = zero, ri = zero;
    for (int k = 0; k + l <= M; ++k) {
      rr += qr[k + l] * qr[k] + qi[k + l] * qi[k];
      ri += qi[k + l] * qr[k] - qr[k + l] * qi[k];
    }
    cosc[l] = l == 0 ? rr : 2.0f * rr;
    sinc[l] = l == 0 ? zero : 2.0f * ri;
  }
  for (int l = 0; l < lanes; ++l) {
    const float b0 = raw_b0[l];
    if (!signal[l]) {
      out[l] = constant_model<float>(0, PixelStatus::no_signal);
      continue;
    }
    if (!q_ok[l]) {
      out[l] = constant_model<float>(b0 / float(kTwoPi), PixelStatus::invalid_measurement);
      continue;
    }
    MeseModel<float>& model = out[l];
    model = MeseModel<float>{};
    model.m = M;
    model.status = PixelStatus::ok;
    for (int k = 0; k <= M; ++k) {
      model.p[k] = Complex<float>(qr[k][l], qi[k][l]);
      model.q[k] = Complex<float>(ur[k][l], ui[k][l]);
      model.cos_coeff[k] = cosc[k][l];
      model.sin_coeff[k] = sinc[k][l];
    }
    model.scale = b0 * (qr[0][l] / float(kTwoPi));
    model.total_mass = b0;
  }
}

template <int M>
void prepare_batch_order(const std::array<std::span<const float>, kMaxSize>& re,
                         const std::array<std::span<const float>, kMaxSize>& im,
                         float relative_shift, std::span<std::uint8_t> shifted_positive,
                         std::span<MeseModel<float>> models) noexcept {
  for (std::size_t first = 0; first < models.size(); first += kPrepareLanes) {
    const int lanes = static_cast<int>(std::min<std::size_t>(kPrepareLanes, models.size() - first));
    prepare_lanes<M>(re, im, first, lanes, relative_shift,
                     shifted_positive.empty() ? nullptr : shifted_positive.data() + first,
                     models.data() + first);
  }
}

}  // namespace

bool mese_prepare_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                        const std::array<std::span<const float>, kMaxSize>& im,
                        std::span<MeseModel<float>> models) noexcept {
  return mese_prepare_batch(m, re, im, 0.0f, {}, models);
}

bool mese_prepare_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                        const std::array<std::span<const float>, kMaxSize>& im,
                        float relative_shift, std::span<std::uint8_t> shifted_positive,
                        std::span<MeseModel<float>> models) noexcept {
  if (m < 1 || m > kMaxOrder) return false;
  if (!shifted_positive.empty() && shifted_positive.size() != models.size()) return false;
  for (int j = 0; j <= m; ++j) {
    if (re[j].size() != models.size()) return false;
    if (j > 0 && im[j].size() != models.size()) return false;
  }
  const float shift = relative_shift;
  switch (m) {
    case 1:
      prepare_batch_order<1>(re, im, shift, shifted_positive, models);
      break;
    case 2:
      prepare_batch_order<2>(re, im, shift, shifted_positive, models);
      break;
    case 3:
      prepare_batch_order<3>(re, im, shift, shifted_positive, models);
      break;
    case 4:
      prepare_batch_order<4>(re, im, shift, shifted_positive, models);
      break;
    case 5:
      prepare_batch_order<5>(re, im, shift, shifted_positive, models);
      break;
    case 6:
      prepare_batch_order<6>(re, im, shift, shifted_positive, models);
      break;
    case 7:
      prepare_batch_order<7>(re, im, shift, shifted_positive, models);
      break;
    default:
      prepare_batch_order<8>(re, im, shift, shifted_positive, models);
      break;
  }
  return true;
}

template MeseModel<float> mese_prepare<float>(std::span<const Complex<float>>) noexcept;
template MeseModel<double> mese_prepare<double>(std::span<const Complex<double>>) noexcept;
template MeseModel<float> mese_prepare_biased<float>(std::span<const Complex<float>>,
                                                     float) noexcept;
template MeseModel<double> mese_prepare_biased<double>(std::span<const Complex<double>>,
                                                       double) noexcept;
template float mese_denominator<float>(const MeseModel<float>&, float) noexcept;
template double mese_denominator<double>(const MeseModel<double>&, double) noexcept;
template float mese_density<float>(const MeseModel<float>&, float) noexcept;
template double mese_density<double>(const MeseModel<double>&, double) noexcept;
template class MeseFrameEvaluator<float>;
template class MeseFrameEvaluator<double>;

}  // namespace tofpipe::core
