// smoothed_confidence_batch (error_bounds.hpp): the per-pixel confidence of BatchSolver —
// smoothed_bounds_prepare + smoothed_bounds + lower/upper — for 16 pixels per SIMD pass (GCC
// vector extensions, one pixel per lane), plus the Prop. 1 test that the moments are biased.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "tofpipe/core/error_bounds.hpp"

namespace tofpipe::core {
namespace {

inline constexpr int kLanes = 16;
typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));
typedef int Mask __attribute__((vector_size(kLanes * sizeof(int))));

Vec lane_sqrt(Vec x) noexcept {
  alignas(64) std::array<float, kLanes> v;
  std::memcpy(v.data(), &x, sizeof(Vec));
  for (float& e : v) e = std::sqrt(std::max(e, 0.0f));
  std::memcpy(&x, v.data(), sizeof(Vec));
  return x;
}

template <int M>
void confidence_lanes(const std::array<std::span<const float>, kMaxSize>& re,
                      const std::array<std::span<const float>, kMaxSize>& im,
                      std::span<const float> phase, float r, float relative_shift,
                      std::size_t first, int lanes, float* confidence,
                      std::uint8_t* not_proven) noexcept {
  constexpr int N = M + 1;
  std::array<Vec, N> br, bi;
  alignas(64) std::array<float, kLanes> cr{}, ci{};
  for (int j = 0; j <= M; ++j) {
    alignas(64) std::array<float, kLanes> x{}, y{};
    for (int l = 0; l < lanes; ++l) {
      x[l] = re[j][first + l];
      y[l] = j == 0 ? 0.0f : im[j][first + l];
    }
    if (j == 0)
      for (int l = lanes; l < kLanes; ++l) x[l] = 1;  // padding: a valid uniform pixel
    std::memcpy(&br[j], x.data(), sizeof(Vec));
    std::memcpy(&bi[j], y.data(), sizeof(Vec));
  }
  // c = r e^{−iθ} per lane (smoothed_bounds).
  for (int l = 0; l < lanes; ++l) {
    cr[l] = r * std::cos(phase[first + l]);
    ci[l] = -r * std::sin(phase[first + l]);
  }
  Vec c_re, c_im;
  std::memcpy(&c_re, cr.data(), sizeof(Vec));
  std::memcpy(&c_im, ci.data(), sizeof(Vec));
  const Vec zero = br[0] * 0.0f;
  const Vec b0 = br[0];
  Mask ok = (b0 - b0) == 0.0f;
  for (int j = 1; j <= M; ++j) ok &= ((br[j] - br[j]) == 0.0f) & ((bi[j] - bi[j]) == 0.0f);
  ok &= b0 > 0.0f;
  const Vec safe_b0 = ok ? b0 : zero + 1.0f;
  // Cholesky T − d·I = L L* (smoothed_bounds_prepare's order of operations); `floor` is the
  // pivot test. T_{ij} = conj(b_{i−j}) for i > j.
  auto cholesky = [&](Vec d, Vec floor, std::array<Vec, N * N>& lr,
                      std::array<Vec, N * N>& li) noexcept {
    Mask good = ok;
    for (int j = 0; j < N; ++j) {
      Vec diag = b0 - d;
      for (int k = 0; k < j; ++k)
        diag -= lr[j * N + k] * lr[j * N + k] + li[j * N + k] * li[j * N + k];
      good &= diag > floor;
      const Vec l = lane_sqrt(good ? diag : zero + 1.0f);
      lr[j * N + j] = l;
      li[j * N + j] = zero;
      for (int i = j + 1; i < N; ++i) {
        Vec sr = br[i - j], si = -bi[i - j];
        for (int k = 0; k < j; ++k) {
          // s −= L_ik conj(L_jk)
          sr -= lr[i * N + k] * lr[j * N + k] + li[i * N + k] * li[j * N + k];
          si -= li[i * N + k] * lr[j * N + k] - lr[i * N + k] * li[j * N + k];
        }
        lr[i * N + j] = sr / l;
        li[i * N + j] = si / l;
      }
    }
    return good;
  };
  std::array<Vec, N * N> lr{}, li{};
  // (1) Prop. 1 on B − relative_shift·b₀·I: biased already (a strictly positive pivot).
  const Mask proven = cholesky(relative_shift * safe_b0, zero, lr, li);
  // (2) the factor of B itself, with smoothed_bounds_prepare's relative pivot floor.
  const Mask factored =
      cholesky(zero, safe_b0 * (64.0f * std::numeric_limits<float>::epsilon()), lr, li);
  // a_j = c^j b₀/2 + Σ_{n<j} c^n conj(b_{j−n}),  v_j = c^j / 2; then y = L⁻¹a, w = L⁻¹v.
  std::array<Vec, N> pr, pi, ar, ai, vr, vi;
  pr[0] = zero + 1.0f;
  pi[0] = zero;
  for (int j = 1; j < N; ++j) {
    pr[j] = pr[j - 1] * c_re - pi[j - 1] * c_im;
    pi[j] = pr[j - 1] * c_im + pi[j - 1] * c_re;
  }
  for (int j = 0; j < N; ++j) {
    Vec sr = pr[j] * (b0 * 0.5f), si = pi[j] * (b0 * 0.5f);
    for (int n = 0; n < j; ++n) {
      // + c^n · conj(b_{j−n})
      sr += pr[n] * br[j - n] + pi[n] * bi[j - n];
      si += pi[n] * br[j - n] - pr[n] * bi[j - n];
    }
    ar[j] = sr;
    ai[j] = si;
    vr[j] = pr[j] * 0.5f;
    vi[j] = pi[j] * 0.5f;
  }
  auto forward = [&](std::array<Vec, N>& xr, std::array<Vec, N>& xi) noexcept {
    for (int i = 0; i < N; ++i) {
      Vec sr = xr[i], si = xi[i];
      for (int k = 0; k < i; ++k) {
        sr -= lr[i * N + k] * xr[k] - li[i * N + k] * xi[k];
        si -= lr[i * N + k] * xi[k] + li[i * N + k] * xr[k];
      }
      xr[i] = sr / lr[i * N + i];
      xi[i] = si / lr[i * N + i];
    }
  };
  forward(ar, ai);
  forward(vr, vi);
  Vec alpha = zero, gamma = zero, beta_r = zero, beta_i = zero;
  for (int j = 0; j < N; ++j) {
    alpha += ar[j] * ar[j] + ai[j] * ai[j];
    gamma += vr[j] * vr[j] + vi[j] * vi[j];
    // β += conj(w_j) y_j
    beta_r += vr[j] * ar[j] + vi[j] * ai[j];
    beta_i += vr[j] * ai[j] - vi[j] * ar[j];
  }
  const float kappa = 1.0f / (2.0f * (1.0f - r * r));
  const Vec off_r = kappa - beta_r, off_i = -beta_i;
  const Vec inv_gamma = 1.0f / gamma;
  const Vec centre = off_r * inv_gamma;
  const Vec radius =
      lane_sqrt((off_r * off_r + off_i * off_i - alpha * gamma) * (inv_gamma * inv_gamma));
  const float two_pi = float(2.0 * std::numbers::pi);
  Vec lower = (centre - radius) / two_pi, upper = (centre + radius) / two_pi;
  // Clamp into the trivial bounds (as smoothed_bounds; non-finite → trivial).
  const Vec t_lower = b0 * ((1.0f - r) / (two_pi * (1.0f + r)));
  const Vec t_upper = b0 * ((1.0f + r) / (two_pi * (1.0f - r)));
  const Mask finite = ((lower - lower) == 0.0f) & ((upper - upper) == 0.0f);
  lower = finite ? lower : t_lower;
  upper = finite ? upper : t_upper;
  lower = lower < t_lower ? t_lower : lower;
  lower = lower > t_upper ? t_upper : lower;
  upper = upper < lower ? lower : upper;
  upper = upper > t_upper ? t_upper : upper;
  Vec ratio = lower / upper;
  const Mask valid =
      proven & factored & (upper > 0.0f) & (lower >= 0.0f) & ((ratio - ratio) == 0.0f);
  ratio = valid ? ratio : zero;
  ratio = ratio < 0.0f ? zero : ratio;
  ratio = ratio > 1.0f ? zero + 1.0f : ratio;
  alignas(64) std::array<float, kLanes> out;
  alignas(64) std::array<int, kLanes> pm;
  std::memcpy(out.data(), &ratio, sizeof(Vec));
  std::memcpy(pm.data(), &proven, sizeof(Mask));
  for (int l = 0; l < lanes; ++l) {
    confidence[first + l] = out[l];
    not_proven[first + l] = pm[l] == 0;
  }
}

template <int M>
void confidence_all(const std::array<std::span<const float>, kMaxSize>& re,
                    const std::array<std::span<const float>, kMaxSize>& im,
                    std::span<const float> phase, float r, float relative_shift,
                    std::span<float> confidence, std::span<std::uint8_t> not_proven) noexcept {
  for (std::size_t first = 0; first < confidence.size(); first += kLanes) {
    const int lanes = int(std::min<std::size_t>(kLanes, confidence.size() - first));
    confidence_lanes<M>(re, im, phase, r, relative_shift, first, lanes, confidence.data(),
                        not_proven.data());
  }
}

}  // namespace

bool smoothed_confidence_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                               const std::array<std::span<const float>, kMaxSize>& im,
                               std::span<const float> phase, float r, float relative_shift,
                               std::span<float> confidence,
                               std::span<std::uint8_t> not_proven) noexcept {
  const std::size_t n = confidence.size();
  if (m < 1 || m > kMaxOrder || phase.size() != n || not_proven.size() != n) return false;
  for (int j = 0; j <= m; ++j)
    if (re[j].size() != n || (j > 0 && im[j].size() != n)) return false;
  switch (m) {
    case 1:
      confidence_all<1>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    case 2:
      confidence_all<2>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    case 3:
      confidence_all<3>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    case 4:
      confidence_all<4>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    case 5:
      confidence_all<5>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    case 6:
      confidence_all<6>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    case 7:
      confidence_all<7>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
    default:
      confidence_all<8>(re, im, phase, r, relative_shift, confidence, not_proven);
      break;
  }
  return true;
}

}  // namespace tofpipe::core
