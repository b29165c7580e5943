// smoothed_confidence_batch (error_bounds.hpp): the per-pixel confidence of BatchSolver —
// smoothed_bounds_prepare + smoothed_bounds + lower/upper — for 16 pixels per SIMD pass (GCC
// vector extensions, one pixel per lane), plus the Prop. 1 test that the moments are biased and,
// in the biasing overload, bias_batch for the pixels that fail it.
//
// Why it is shaped this way (issue 5: the pass sits on the 30 fps critical path):
//  - T = L D L* (unit L) instead of Cholesky T = L L*: no square root per column (GCC's vector
//    extensions have none, so each one was 16 scalar calls), one reciprocal per column instead of
//    a division per entry. α = a*T⁻¹a = Σ |(L⁻¹a)_j|² / d_j (likewise β, γ) is the same number;
//    d_j is the scalar path's pivot L_jj², so the pivot tests are the same tests.
//  - cos/sin of the 16 phases by one vector polynomial (Cephes sinf/cosf), not 32 libm calls.
//  - Pixels whose moments are not biased yet are biased 16 per pass (bias_batch) and re-enter
//    the SIMD pass, instead of an eigen solve per pixel on the scalar path.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "lane_sincos.hpp"
#include "tofpipe/core/error_bounds.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

inline constexpr int kLanes = 16;
typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));
typedef int Mask __attribute__((vector_size(kLanes * sizeof(int))));

/// Pixels biased per bias_batch call (stack scratch of the biasing overload: ≈ 10 KiB).
inline constexpr std::size_t kBiasChunk = 128;

/// A complex number per lane. One set of helpers for the complex products that the
/// factorisation, the solves and the a_j sums all repeat.
struct CVec {
  Vec re, im;
};

inline CVec operator+(CVec a, CVec b) noexcept {
  return {a.re + b.re, a.im + b.im};
}
inline CVec operator-(CVec a, CVec b) noexcept {
  return {a.re - b.re, a.im - b.im};
}
inline CVec operator*(CVec a, Vec s) noexcept {
  return {a.re * s, a.im * s};
}
inline CVec operator*(CVec a, float s) noexcept {
  return {a.re * s, a.im * s};
}
inline CVec mul(CVec a, CVec b) noexcept {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
/// a · conj(b)
inline CVec mul_conj(CVec a, CVec b) noexcept {
  return {a.re * b.re + a.im * b.im, a.im * b.re - a.re * b.im};
}
inline Vec norm(CVec a) noexcept {
  return a.re * a.re + a.im * a.im;
}
inline Mask finite(Vec x) noexcept {
  return (x - x) == 0.0f;
}

Vec load(const float* x) noexcept {
  Vec v;
  std::memcpy(&v, x, sizeof(Vec));
  return v;
}

template <class A>
Vec load_array(const A& x) noexcept {
  static_assert(sizeof(A) == sizeof(Vec));
  return load(x.data());
}

/// The moments of one 16-pixel pass. Lanes past the last pixel hold the uniform density b₀ = 1
/// (valid, harmless; their results are not stored).
template <int M>
struct PassInput {
  std::array<CVec, M + 1> b;  ///< b_j; b[0].im = 0
  Vec theta;                  ///< phase [rad]
};

/// Pixels first .. first + lanes − 1 of the structure-of-arrays input.
template <int M>
void load_soa(const std::array<std::span<const float>, kMaxSize>& re,
              const std::array<std::span<const float>, kMaxSize>& im, std::span<const float> phase,
              std::size_t first, int lanes, PassInput<M>& in) noexcept {
  if (lanes == kLanes) {
    for (int j = 0; j <= M; ++j)
      in.b[j] = {load(re[j].data() + first), j == 0 ? Vec{} : load(im[j].data() + first)};
    in.theta = load(phase.data() + first);
    return;
  }
  for (int j = 0; j <= M; ++j) {
    alignas(64) std::array<float, kLanes> x{}, y{};
    for (int l = 0; l < lanes; ++l) {
      x[l] = re[j][first + l];
      y[l] = j == 0 ? 0.0f : im[j][first + l];
    }
    if (j == 0) std::fill(x.begin() + lanes, x.end(), 1.0f);
    in.b[j] = {load_array(x), load_array(y)};
  }
  alignas(64) std::array<float, kLanes> t{};
  for (int l = 0; l < lanes; ++l) t[l] = phase[first + l];
  in.theta = load_array(t);
}

/// `lanes` pixels of an array-of-structures buffer (the biased pixels), phases alongside.
template <int M>
void load_aos(const std::array<Complex<float>, kMaxSize>* pixels, const float* phase, int lanes,
              PassInput<M>& in) noexcept {
  for (int j = 0; j <= M; ++j) {
    alignas(64) std::array<float, kLanes> x{}, y{};
    for (int l = 0; l < lanes; ++l) {
      x[l] = pixels[l][j].real();
      y[l] = j == 0 ? 0.0f : pixels[l][j].imag();
    }
    if (j == 0) std::fill(x.begin() + lanes, x.end(), 1.0f);
    in.b[j] = {load_array(x), load_array(y)};
  }
  alignas(64) std::array<float, kLanes> t{};
  std::copy(phase, phase + lanes, t.begin());
  in.theta = load_array(t);
}

Vec lane_sqrt(Vec x) noexcept {
  for (int l = 0; l < kLanes; ++l) x[l] = std::sqrt(std::max(x[l], 0.0f));
  return x;
}

/// T − shift·I = L D L* (T_{ij} = b_{j−i}, conj(b_{i−j}) below the diagonal; L unit lower,
/// row-major N×N in `l`, strictly lower part written; inv_d = 1/d_j). A lane counts as factored
/// when every pivot d_j > floor (smoothed_bounds_prepare's test on L_jj² = d_j); failed lanes go
/// on with d_j = 1 (harmless numbers, masked by the result).
template <int M>
Mask ldl(const std::array<CVec, M + 1>& b, Vec shift, Vec floor, Mask good,
         std::array<CVec, (M + 1) * (M + 1)>& l, std::array<Vec, M + 1>& inv_d) noexcept {
  constexpr int N = M + 1;
  const Vec one = floor * 0.0f + 1.0f;
  std::array<Vec, N> d;
  for (int j = 0; j < N; ++j) {
    // t_k = conj(L_jk)·d_k, shared by the pivot and the column below it.
    std::array<CVec, N> t;
    Vec diag = b[0].re - shift;
    for (int k = 0; k < j; ++k) {
      const CVec ljk = l[j * N + k];
      t[k] = CVec{ljk.re, -ljk.im} * d[k];
      diag -= norm(ljk) * d[k];
    }
    good &= diag > floor;
    d[j] = good ? diag : one;
    inv_d[j] = 1.0f / d[j];
    for (int i = j + 1; i < N; ++i) {
      CVec s{b[i - j].re, -b[i - j].im};
      for (int k = 0; k < j; ++k) s = s - mul(l[i * N + k], t[k]);
      l[i * N + j] = s * inv_d[j];
    }
  }
  return good;
}

/// x ← L⁻¹ x for unit lower L.
template <int M>
void forward_unit(const std::array<CVec, (M + 1) * (M + 1)>& l,
                  std::array<CVec, M + 1>& x) noexcept {
  constexpr int N = M + 1;
  for (int i = 1; i < N; ++i)
    for (int k = 0; k < i; ++k) x[i] = x[i] - mul(l[i * N + k], x[k]);
}

struct PassOutput {
  Vec confidence;
  Mask proven;  ///< B − relative_shift·b₀·I positive definite (all ones when not tested)
};

/// One pass: smoothed_bounds_prepare + smoothed_bounds + BatchSolver's lower/upper rule, for the
/// 16 lanes of `in`. test_biased: also the Prop. 1 test on B − relative_shift·b₀·I; a lane that
/// fails it gets confidence 0.
template <int M>
PassOutput confidence_pass(const PassInput<M>& in, float r, float relative_shift,
                           bool test_biased) noexcept {
  constexpr int N = M + 1;
  const Vec b0 = in.b[0].re;
  const Vec zero = b0 * 0.0f;
  Mask ok = finite(b0) & (b0 > 0.0f);
  for (int j = 1; j <= M; ++j) ok &= finite(in.b[j].re) & finite(in.b[j].im);
  // The bounds are homogeneous of degree 1 in b and the confidence of degree 0: work with b/b₀
  // (b₀ → 1), which keeps α, γ and ρ² inside float's range for any b₀ (the products reach b₀²).
  const Vec inv_b0 = 1.0f / (ok ? b0 : zero + 1.0f);
  std::array<CVec, N> b;
  b[0] = {zero + 1.0f, zero};
  for (int j = 1; j <= M; ++j) b[j] = in.b[j] * inv_b0;
  std::array<CVec, N * N> l;
  std::array<Vec, N> inv_d;
  Mask proven = ok | ~ok;
  // (1) Prop. 1 on B − relative_shift·b₀·I: biased already (a strictly positive pivot).
  if (test_biased) proven = ldl<M>(b, zero + relative_shift, zero, ok, l, inv_d);
  // (2) the factor of B itself, with smoothed_bounds_prepare's relative pivot floor.
  const Mask factored =
      ldl<M>(b, zero, zero + 64.0f * std::numeric_limits<float>::epsilon(), ok, l, inv_d);
  // c = r e^{−iθ}; a_j = c^j b₀/2 + Σ_{n<j} c^n conj(b_{j−n}),  v_j = c^j / 2 (smoothed_bounds).
  Vec cos_t, sin_t;
  detail::lane_sincos(in.theta, cos_t, sin_t);
  const CVec c{cos_t * r, -sin_t * r};
  std::array<CVec, N> power, a, v;
  power[0] = {zero + 1.0f, zero};
  for (int j = 1; j < N; ++j) power[j] = mul(power[j - 1], c);
  for (int j = 0; j < N; ++j) {
    CVec s = power[j] * 0.5f;
    for (int n = 0; n < j; ++n) s = s + mul_conj(power[n], b[j - n]);
    a[j] = s;
    v[j] = power[j] * 0.5f;
  }
  forward_unit<M>(l, a);
  forward_unit<M>(l, v);
  // α = a*T⁻¹a, γ = v*T⁻¹v, β = v*T⁻¹a with T⁻¹ = L⁻* D⁻¹ L⁻¹.
  Vec alpha = zero, gamma = zero;
  CVec beta{zero, zero};
  for (int j = 0; j < N; ++j) {
    alpha += norm(a[j]) * inv_d[j];
    gamma += norm(v[j]) * inv_d[j];
    beta = beta + mul_conj(a[j], v[j]) * inv_d[j];
  }
  // Disk |x − x_c| ≤ ρ of x = F(c) (header): x_c = (κ − β)/γ, ρ² = (|κ − β|² − αγ)/γ².
  const float kappa = 1.0f / (2.0f * (1.0f - r * r));
  const CVec offset{kappa - beta.re, -beta.im};
  const Vec inv_gamma = 1.0f / gamma;
  const Vec centre = offset.re * inv_gamma;
  const Vec radius = lane_sqrt((norm(offset) - alpha * gamma) * (inv_gamma * inv_gamma));
  const float inv_two_pi = float(1.0 / (2.0 * std::numbers::pi));
  Vec lower = (centre - radius) * inv_two_pi, upper = (centre + radius) * inv_two_pi;
  // Clamp into the trivial bounds of unit mass (as smoothed_bounds; non-finite → trivial).
  const Vec t_lower = zero + (1.0f - r) * inv_two_pi / (1.0f + r);
  const Vec t_upper = zero + (1.0f + r) * inv_two_pi / (1.0f - r);
  const Mask bounded = finite(lower) & finite(upper);
  lower = bounded ? lower : t_lower;
  upper = bounded ? upper : t_upper;
  lower = lower < t_lower ? t_lower : lower;
  lower = lower > t_upper ? t_upper : lower;
  upper = upper < lower ? lower : upper;
  upper = upper > t_upper ? t_upper : upper;
  Vec ratio = lower / upper;
  const Mask valid = proven & factored & (upper > 0.0f) & (lower >= 0.0f) & finite(ratio);
  ratio = valid ? ratio : zero;
  ratio = ratio < 0.0f ? zero : ratio;
  ratio = ratio > 1.0f ? zero + 1.0f : ratio;
  return {ratio, proven & ok};
}

/// The tested pass over `count` SoA pixels, kLanes at a time: per_lane(pixel, in, out, lane)
/// for every pixel, with the group's input and output.
template <int M, class PerLane>
void tested_pass(const std::array<std::span<const float>, kMaxSize>& re,
                 const std::array<std::span<const float>, kMaxSize>& im,
                 std::span<const float> phase, float r, float relative_shift, std::size_t count,
                 PerLane&& per_lane) noexcept {
  PassInput<M> in;
  for (std::size_t first = 0; first < count; first += kLanes) {
    const int lanes = int(std::min<std::size_t>(kLanes, count - first));
    load_soa<M>(re, im, phase, first, lanes, in);
    const PassOutput out = confidence_pass<M>(in, r, relative_shift, true);
    for (int l = 0; l < lanes; ++l) per_lane(first + l, in, out, l);
  }
}

template <int M>
void confidence_all(const std::array<std::span<const float>, kMaxSize>& re,
                    const std::array<std::span<const float>, kMaxSize>& im,
                    std::span<const float> phase, float r, float relative_shift,
                    std::span<float> confidence, std::span<std::uint8_t> not_proven) noexcept {
  tested_pass<M>(re, im, phase, r, relative_shift, confidence.size(),
                 [&](std::size_t p, const PassInput<M>&, const PassOutput& out, int l) noexcept {
                   confidence[p] = out.confidence[l];
                   not_proven[p] = out.proven[l] == 0;
                 });
}

/// The biasing overload: as confidence_all, then the pixels that failed the test (with signal)
/// are biased by bias_batch, kBiasChunk at a time, and go through the pass again untested —
/// BatchSolver::confidence_at's bias-then-bound, with bias<float> replaced by bias_batch.
template <int M>
void confidence_all_biased(const std::array<std::span<const float>, kMaxSize>& re,
                           const std::array<std::span<const float>, kMaxSize>& im,
                           std::span<const float> phase, float r, float relative_shift,
                           float relative_bias, BiasMode mode, std::span<float> confidence,
                           std::span<std::uint8_t> biased) noexcept {
  std::array<std::array<Complex<float>, kMaxSize>, kBiasChunk> pixels;
  std::array<BiasResult<float>, kBiasChunk> results;
  std::array<float, kBiasChunk> pixel_phase;
  std::array<std::size_t, kBiasChunk> index;
  std::size_t pending = 0;
  auto flush = [&]() noexcept {
    if (pending == 0) return;
    bias_batch(M, std::span(pixels.data(), pending), relative_bias, mode,
               std::span(results.data(), pending));
    PassInput<M> in;
    for (std::size_t first = 0; first < pending; first += kLanes) {
      const int lanes = int(std::min<std::size_t>(kLanes, pending - first));
      load_aos<M>(pixels.data() + first, pixel_phase.data() + first, lanes, in);
      const PassOutput out = confidence_pass<M>(in, r, relative_shift, false);
      for (int l = 0; l < lanes; ++l) confidence[index[first + l]] = out.confidence[l];
    }
    pending = 0;
  };
  tested_pass<M>(re, im, phase, r, relative_shift, confidence.size(),
                 [&](std::size_t p, const PassInput<M>& in, const PassOutput& out, int l) noexcept {
                   confidence[p] = out.confidence[l];
                   // confidence_at biases only pixels with b₀ > 0 (the rest: 0); non-finite ones
                   // stay 0.
                   const bool to_bias =
                       out.proven[l] == 0 && in.b[0].re[l] > 0.0f && std::isfinite(in.b[0].re[l]);
                   biased[p] = to_bias;
                   if (!to_bias) return;
                   bool all_finite = true;
                   for (int j = 0; j <= M; ++j) {
                     pixels[pending][j] = Complex<float>(in.b[j].re[l], in.b[j].im[l]);
                     all_finite =
                         all_finite && std::isfinite(in.b[j].re[l]) && std::isfinite(in.b[j].im[l]);
                   }
                   if (!all_finite) {
                     biased[p] = 0;
                     return;
                   }
                   pixel_phase[pending] = in.theta[l];
                   index[pending++] = p;
                   if (pending == kBiasChunk) flush();
                 });
  flush();
}

/// f.template operator()<M>() for the compile-time order M = m (1..kMaxOrder).
template <class F>
void dispatch(int m, F&& f) noexcept {
  switch (m) {
    case 1:
      return f.template operator()<1>();
    case 2:
      return f.template operator()<2>();
    case 3:
      return f.template operator()<3>();
    case 4:
      return f.template operator()<4>();
    case 5:
      return f.template operator()<5>();
    case 6:
      return f.template operator()<6>();
    case 7:
      return f.template operator()<7>();
    default:
      return f.template operator()<8>();
  }
}

bool consistent(int m, const std::array<std::span<const float>, kMaxSize>& re,
                const std::array<std::span<const float>, kMaxSize>& im,
                std::span<const float> phase, std::size_t n, std::size_t flags) noexcept {
  if (m < 1 || m > kMaxOrder || phase.size() != n || flags != n) return false;
  for (int j = 0; j <= m; ++j)
    if (re[j].size() != n || (j > 0 && im[j].size() != n)) return false;
  return true;
}

}  // namespace

bool smoothed_confidence_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                               const std::array<std::span<const float>, kMaxSize>& im,
                               std::span<const float> phase, float r, float relative_shift,
                               std::span<float> confidence,
                               std::span<std::uint8_t> not_proven) noexcept {
  if (!consistent(m, re, im, phase, confidence.size(), not_proven.size())) return false;
  dispatch(m, [&]<int M>() noexcept {
    confidence_all<M>(re, im, phase, r, relative_shift, confidence, not_proven);
  });
  return true;
}

bool smoothed_confidence_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                               const std::array<std::span<const float>, kMaxSize>& im,
                               std::span<const float> phase, float r, float relative_shift,
                               const ConfidenceBiasing& biasing, std::span<float> confidence,
                               std::span<std::uint8_t> biased) noexcept {
  if (!consistent(m, re, im, phase, confidence.size(), biased.size())) return false;
  dispatch(m, [&]<int M>() noexcept {
    confidence_all_biased<M>(re, im, phase, r, relative_shift, biasing.relative_bias, biasing.mode,
                             confidence, biased);
  });
  return true;
}

}  // namespace tofpipe::core
