// bias<float>() for many pixels at once (seed 000, Sec. 4.3): the eigen solve λ_min(A₀) of
// min_eigen_zero_diagonal runs kBiasBatchLanes pixels per Levinson pass, one pixel per lane of a
// GCC vector. Only the O(m²) recursion is vectorised; the bracket control (Newton bound, Illinois
// secant, bisection safeguard) is min_eigen's scalar code run per lane on that lane's numbers, and
// the recursion (lane_levinson.hpp, shared with calibration's fast_bias) performs min_eigen's
// float operations in the same order, so each lane follows the per-pixel iteration step by step
// up to the rounding of fused multiply-adds (toeplitz.cpp documents the method).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "tofpipe/core/lane_levinson.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {
namespace {

typedef float BiasVector __attribute__((vector_size(kBiasBatchLanes * sizeof(float))));

bool finite_pixel(const std::array<Complex<float>, kMaxSize>& b, int size) noexcept {
  for (int j = 0; j < size; ++j)
    if (!std::isfinite(b[j].real()) || !std::isfinite(b[j].imag())) return false;
  return true;
}

/// levinson_shifted of A₀ − x·I for every lane at once (lane_levinson.hpp): E_k, min_eigen's
/// Newton bound (its divisions run there in SIMD; per lane they are the bulk of the bracket
/// control's cost) and the first failed order (−1: positive definite).
template <int M>
using LaneLevinson = LaneLevinsonPass<M, BiasVector>;

/// One lane's bracket state: min_eigen's locals.
struct LaneBracket {
  float lo = 0, hi = 0, hi_weight = 1;
  bool hi_evaluated = false;
  bool active = false;
  bool solved = false;  ///< λ comes from this bracket (else 0, or NaN for the scalar path)
  int hi_failed_at = 0;
  int iteration = 0;
  std::array<float, kMaxSize> error_lo{};  ///< E_k at lo (positive definite)
  std::array<float, kMaxSize> error_hi{};  ///< E_k at hi (failed at hi_failed_at)
  std::array<float, 3> width_history{};
};

/// λ_min(A₀) for `lanes` pixels (min_eigen_zero_diagonal<float>, clamped to ≤ 0). A lane whose
/// Gershgorin start is not verified positive definite (cannot happen for finite input) gets NaN
/// and the caller takes the scalar path for it.
template <int M>
void zero_diagonal_min_eigen_lanes(const std::array<Complex<float>, kMaxSize>* pixels, int lanes,
                                   float* lambda) noexcept {
  using V = BiasVector;
  constexpr float eps = std::numeric_limits<float>::epsilon();
  std::array<V, M + 1> br{}, bi{};
  for (int j = 1; j <= M; ++j) {
    alignas(64) std::array<float, kBiasBatchLanes> r{}, i{};
    for (int l = 0; l < lanes; ++l) {
      r[l] = pixels[l][j].real();
      i[l] = pixels[l][j].imag();
    }
    std::memcpy(&br[j], r.data(), sizeof(V));
    std::memcpy(&bi[j], i.data(), sizeof(V));
  }
  std::array<LaneBracket, kBiasBatchLanes> lane{};
  std::array<float, kBiasBatchLanes> scale{}, stop_width{};
  alignas(64) std::array<float, kBiasBatchLanes> x{};
  for (int l = 0; l < kBiasBatchLanes; ++l) {
    float s = 0.0f;  // toeplitz_scale of A₀: |0| + 2 Σ|b_j|
    if (l < lanes)
      for (int j = 1; j <= M; ++j) s += 2.0f * std::abs(pixels[l][j]);
    scale[l] = s;
    stop_width[l] = 4.0f * eps * s;
    // Below every Gershgorin disc, with min_eigen's margin (b0 = 0).
    x[l] = 0.0f - (s - 0.0f) - 16.0f * eps * s;
    if (l >= lanes || !(s > 0.0f) || !std::isfinite(s)) x[l] = -1.0f;  // padding, or B = 0
  }
  LaneLevinson<M> at;
  V shift;
  std::memcpy(&shift, x.data(), sizeof(V));
  lane_levinson<M, false>(br, bi, shift, at);
  bool any_active = false;
  for (int l = 0; l < lanes; ++l) {
    LaneBracket& s = lane[l];
    lambda[l] = 0.0f;
    if (!(scale[l] > 0.0f) || !std::isfinite(scale[l])) continue;  // B = 0: λ = 0
    if (at.failed[l] >= 0) {
      lambda[l] = std::numeric_limits<float>::quiet_NaN();  // scalar path (Gershgorin retries)
      continue;
    }
    s.lo = x[l];
    s.hi = std::min(0.0f, at.newton[l]);
    for (int k = 0; k <= M; ++k) s.error_lo[k] = at.error[k][l];
    s.width_history.fill(std::numeric_limits<float>::infinity());
    s.active = true;
    s.solved = true;
    any_active = true;
  }
  constexpr int kMaxIterations = 100;
  while (any_active) {
    for (int l = 0; l < kBiasBatchLanes; ++l) {
      LaneBracket& s = lane[l];
      if (s.active && !(s.iteration < kMaxIterations && s.hi - s.lo > stop_width[l]))
        s.active = false;
      if (!s.active) {
        x[l] = s.solved ? s.lo : -1.0f;  // a positive definite point (its result is unused)
        continue;
      }
      float point;
      if (!s.hi_evaluated) {
        point = s.hi;  // Newton point
      } else {
        const int j = std::max(s.hi_failed_at, 0);
        const float e_lo = s.error_lo[j];
        const float e_hi = s.hi_weight * s.error_hi[j];
        point = (e_lo - e_hi > 0.0f) ? s.lo + e_lo * (s.hi - s.lo) / (e_lo - e_hi)
                                     : 0.5f * (s.lo + s.hi);
        point = std::min(point, s.hi - stop_width[l]);
        const bool slow = (s.hi - s.lo) > 0.5f * s.width_history[s.iteration % 3];
        if (!(point > s.lo && point < s.hi) || slow) point = 0.5f * (s.lo + s.hi);
      }
      if (!(point > s.lo && point <= s.hi)) {
        s.active = false;  // no representable progress left
        x[l] = s.lo;
        continue;
      }
      x[l] = point;
    }
    any_active = false;
    for (int l = 0; l < lanes; ++l) any_active = any_active || lane[l].active;
    if (!any_active) break;
    std::memcpy(&shift, x.data(), sizeof(V));
    lane_levinson<M, false>(br, bi, shift, at);
    for (int l = 0; l < lanes; ++l) {
      LaneBracket& s = lane[l];
      if (!s.active) continue;
      if (at.failed[l] < 0) {
        s.lo = x[l];
        const float new_hi = std::min(s.hi, at.newton[l]);
        for (int k = 0; k <= M; ++k) s.error_lo[k] = at.error[k][l];
        s.hi_evaluated = s.hi_evaluated && new_hi >= s.hi;
        s.hi_weight *= 0.5f;
        s.hi = std::max(new_hi, s.lo);
      } else {
        s.hi = x[l];
        s.hi_failed_at = at.failed[l];
        for (int k = 0; k <= M; ++k) s.error_hi[k] = at.error[k][l];
        s.hi_evaluated = true;
        s.hi_weight = 1.0f;
      }
      s.width_history[s.iteration % 3] = s.hi - s.lo;
      ++s.iteration;
    }
  }
  for (int l = 0; l < lanes; ++l) {
    const LaneBracket& s = lane[l];
    if (s.solved) lambda[l] = std::min(s.lo + 0.5f * (s.hi - s.lo), 0.0f);
  }
}

template <int M>
void bias_batch_order(std::span<std::array<Complex<float>, kMaxSize>> pixels,
                      float relative_epsilon, BiasMode mode,
                      std::span<BiasResult<float>> results) noexcept {
  constexpr int size = M + 1;
  for (std::size_t first = 0; first < pixels.size(); first += kBiasBatchLanes) {
    const int lanes =
        static_cast<int>(std::min<std::size_t>(kBiasBatchLanes, pixels.size() - first));
    // Non-finite pixels are left alone (as bias()); a finite stand-in keeps their lane harmless.
    std::array<std::array<Complex<float>, kMaxSize>, kBiasBatchLanes> lane_pixels{};
    std::array<bool, kBiasBatchLanes> finite{};
    for (int l = 0; l < lanes; ++l) {
      finite[l] = finite_pixel(pixels[first + l], size) && std::isfinite(relative_epsilon);
      if (finite[l]) lane_pixels[l] = pixels[first + l];
    }
    std::array<float, kBiasBatchLanes> lambda_zero_diagonal{};
    zero_diagonal_min_eigen_lanes<M>(lane_pixels.data(), lanes, lambda_zero_diagonal.data());
    for (int l = 0; l < lanes; ++l) {
      std::array<Complex<float>, kMaxSize>& b = pixels[first + l];
      BiasResult<float>& result = results[first + l];
      result = BiasResult<float>{};
      if (!finite[l]) continue;
      const std::span<Complex<float>> span(b.data(), size);
      if (std::isnan(lambda_zero_diagonal[l])) {
        result = bias<float>(span, relative_epsilon, mode);
        continue;
      }
      // bias<float>'s decision and update on the lane's λ_min(A₀).
      const float lzd = lambda_zero_diagonal[l];
      const float b0 = b[0].real();
      const float lambda_before = b0 + lzd;
      result.lambda_min_before = lambda_before;
      result.lambda_min_after = lambda_before;
      const float epsilon = b0 > 0.0f ? relative_epsilon * b0 : relative_epsilon * (-lzd);
      if (!(lambda_before < epsilon)) continue;
      result.changed = true;
      if (mode == BiasMode::scale_harmonics && b0 > epsilon && lzd < 0.0f) {
        const float s = std::clamp((b0 - epsilon) / (-lzd), 0.0f, 1.0f);
        for (int j = 1; j < size; ++j) b[j] *= s;
        result.scale = s;
        result.lambda_min_after = b0 + s * lzd;
        continue;
      }
      b[0] = Complex<float>(epsilon - lzd, 0.0f);
      result.lambda_min_after = epsilon;
    }
  }
}

}  // namespace

bool bias_batch(int m, std::span<std::array<Complex<float>, kMaxSize>> pixels,
                float relative_epsilon, BiasMode mode,
                std::span<BiasResult<float>> results) noexcept {
  if (m < 0 || m > kMaxOrder || results.size() != pixels.size()) return false;
  switch (m) {
    case 0:
      bias_batch_order<0>(pixels, relative_epsilon, mode, results);
      break;
    case 1:
      bias_batch_order<1>(pixels, relative_epsilon, mode, results);
      break;
    case 2:
      bias_batch_order<2>(pixels, relative_epsilon, mode, results);
      break;
    case 3:
      bias_batch_order<3>(pixels, relative_epsilon, mode, results);
      break;
    case 4:
      bias_batch_order<4>(pixels, relative_epsilon, mode, results);
      break;
    case 5:
      bias_batch_order<5>(pixels, relative_epsilon, mode, results);
      break;
    case 6:
      bias_batch_order<6>(pixels, relative_epsilon, mode, results);
      break;
    case 7:
      bias_batch_order<7>(pixels, relative_epsilon, mode, results);
      break;
    default:
      bias_batch_order<8>(pixels, relative_epsilon, mode, results);
      break;
  }
  return true;
}

}  // namespace tofpipe::core
