// fast_bias_block: biasing of kFastBiasLanes pixels per pass, everything in GCC vectors (the
// header gives the method; core/src/toeplitz.cpp's min_eigen is the scalar reference whose
// bracket control this repeats lane by lane, with a relative stop and a first bracket that fits
// pixels needing biasing).
#include "tofpipe/calibration/fast_bias.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "tofpipe/core/lane_levinson.hpp"

namespace tofpipe::calibration {
namespace {

using Cf = core::Complex<float>;
typedef float V __attribute__((vector_size(kFastBiasLanes * sizeof(float))));
typedef int I __attribute__((vector_size(kFastBiasLanes * sizeof(int))));

constexpr float kEps = std::numeric_limits<float>::epsilon();
// Lower-end guesses: λ_min(A₀) ≥ −(1 + γ)·b_0 ⇔ λ_min(B) ≥ −γ·b_0. A pixel that needs biasing is
// PSD up to noise, so γ = 0.05 holds for most; then γ = 0.5, then the Gershgorin bound (on the
// sim's mirror wall this ladder needs 7.6 / 9.4 passes per block at m = 3 / 4; γ = 0.25 alone
// 8.2 / 9.9, γ = 0.01: 9.8 / 11.5).
constexpr float kGamma = 0.05f;
constexpr float kGammaWide = 0.5f;
constexpr int kMaxIterations = 80;

V load(const std::array<float, kFastBiasLanes>& a) noexcept {
  V v;
  std::memcpy(&v, a.data(), sizeof(V));
  return v;
}
void store(std::array<float, kFastBiasLanes>& a, const V& v) noexcept {
  std::memcpy(a.data(), &v, sizeof(V));
}
V splat(float x) noexcept {
  return V{} + x;
}
V vmin(V a, V b) noexcept {
  return a < b ? a : b;
}
V vmax(V a, V b) noexcept {
  return a > b ? a : b;
}
bool any(I mask) noexcept {
  // OR of the lanes as 64-bit words (vectorises to a test instead of 16 compares).
  typedef long long W __attribute__((vector_size(sizeof(I))));
  const W w = reinterpret_cast<W>(mask);
  long long bits = 0;
  for (std::size_t k = 0; k < sizeof(I) / sizeof(long long); ++k) bits |= w[k];
  return bits != 0;
}

/// One Levinson pass of every lane (core/include/tofpipe/core/lane_levinson.hpp), with the proven
/// lower bound (`lower`) that the main loop keeps.
template <int M>
using Pass = core::LaneLevinsonPass<M, V>;

/// E_j per lane at the lane's order j.
template <int M>
V at_order(const std::array<V, M + 1>& error, I order) noexcept {
  V v = error[0];
  for (int k = 1; k <= M; ++k) v = order == k ? error[k] : v;
  return v;
}

template <int M>
FastBiasLanes solve(FastBiasBlock& block, std::uint32_t mask,
                    const FastBiasParams& params) noexcept {
  FastBiasLanes result;
  result.scale.fill(1.0f);
  // Lanes the vector path takes: present, finite, b_0 > 0 (else core::bias or nothing).
  alignas(64) std::array<float, kFastBiasLanes> use{};
  std::uint32_t scalar = 0;
  // The vector path needs 0 < (1 + margin)·ε/b_0 < 1; anything else goes to core::bias.
  const bool vector_epsilon = params.relative_epsilon > 0.0f && params.margin >= 0.0f &&
                              (1.0f + params.margin) * params.relative_epsilon < 1.0f;
  const bool finite_epsilon = std::isfinite(params.relative_epsilon);
  for (int l = 0; l < kFastBiasLanes; ++l) {
    if (!(mask >> l & 1u)) continue;  // not ours: untouched
    bool finite = finite_epsilon;
    for (int j = 0; j <= M; ++j)
      finite = finite && std::isfinite(block.re[j][l]) && (j == 0 || std::isfinite(block.im[j][l]));
    if (!finite) continue;  // left alone, not changed (as core::bias)
    if (block.re[0][l] > 0.0f && vector_epsilon)
      use[l] = 1.0f;
    else
      scalar |= 1u << l;
  }
  const I lane_used = load(use) > 0.0f;
  std::array<V, M + 1> br{}, bi{};
  V scale{};  // Gershgorin scale of A₀: 2 Σ|b_j|
  for (int j = 1; j <= M; ++j) {
    br[j] = lane_used ? load(block.re[j]) : V{};
    bi[j] = lane_used ? load(block.im[j]) : V{};
    for (int l = 0; l < kFastBiasLanes; ++l)
      scale[l] += 2.0f * std::sqrt(br[j][l] * br[j][l] + bi[j][l] * bi[j][l]);
  }
  const V b0 = lane_used ? load(block.re[0]) : splat(1.0f);
  const V epsilon = params.relative_epsilon * b0;

  // Pass 1: Prop. 1 on B − ε·I. Positive definite: λ_min(B) > ε, nothing to do.
  Pass<M> at;
  int passes = 1;
  V hi = epsilon - b0;
  core::lane_levinson<M, true>(br, bi, hi, at);
  I active = lane_used & (at.failed >= 0);
  if (any(active)) {
    // The failed test point is the upper end of the bracket.
    I hi_order = at.failed;
    V e_hi = at_order<M>(at.error, hi_order);
    I hi_evaluated = active;
    V hi_weight = splat(1.0f);
    const V gershgorin = -scale - 16.0f * kEps * scale;
    V lo = vmin(vmax(-(1.0f + kGamma) * b0, gershgorin), hi);
    std::array<V, M + 1> e_lo{};
    V proven = lo;  // best proven lower bound: max over PD points x of max(x, lower(x))
    // Pass 2 (and 3 where needed): a positive-definite lower end.
    I need_lo = active;
    for (int attempt = 0; attempt < 3 && any(need_lo); ++attempt) {
      if (attempt == 1) lo = need_lo ? vmin(vmax(-(1.0f + kGammaWide) * b0, gershgorin), lo) : lo;
      if (attempt == 2) lo = need_lo ? gershgorin : lo;
      core::lane_levinson<M, true>(br, bi, need_lo ? lo : gershgorin, at);
      ++passes;
      const I pd = need_lo & (at.failed < 0);
      const I failed = need_lo & (at.failed >= 0);
      proven = pd ? vmax(lo, at.lower) : proven;
      for (int k = 0; k <= M; ++k) e_lo[k] = pd ? at.error[k] : e_lo[k];
      const V new_hi = vmin(hi, at.newton);
      hi_evaluated = pd ? (hi_evaluated & (new_hi >= hi)) : hi_evaluated;
      hi = pd ? vmax(new_hi, lo) : hi;
      // A failed lower guess is a better upper end.
      hi_evaluated = failed ? I{} - 1 : hi_evaluated;
      e_hi = failed ? at_order<M>(at.error, at.failed) : e_hi;
      hi_order = failed ? at.failed : hi_order;
      hi = failed ? lo : hi;
      need_lo = failed;
    }
    // Lanes without a verified start (not for finite input): core::bias.
    for (int l = 0; l < kFastBiasLanes; ++l)
      if (need_lo[l]) {
        scalar |= 1u << l;
        active[l] = 0;
      }
    const I solved = active;

    // Main loop: min_eigen's Illinois secant / bisection, every lane at once, on the bracket
    // [proven, hi]. Two changes make it converge in about half the passes: points below the
    // proven lower bound are never tried (the secant from lo undershoots into that range), and
    // instead of evaluating the Newton upper bound (which fails by construction and only yields
    // a secant end) the middle of [proven, hi] is tried.
    std::array<V, 3> width_history{splat(INFINITY), splat(INFINITY), splat(INFINITY)};
    for (int it = 0; it < kMaxIterations; ++it) {
      const V stop = vmax(kFastBiasTolerance * -hi, 4.0f * kEps * scale);
      active &= (hi - proven) > stop;
      const V mid = 0.5f * (proven + hi);
      const V e_lo_j = at_order<M>(e_lo, hi_order);
      const V e_hi_w = hi_weight * e_hi;
      const V denominator = e_lo_j - e_hi_w;
      V secant = denominator > 0.0f ? lo + e_lo_j * (hi - lo) / denominator : mid;
      secant = vmax(vmin(secant, hi - stop), proven);
      const I slow = (hi - proven) > 0.5f * width_history[it % 3];
      secant = ((secant > lo) & (secant < hi) & ~slow) ? secant : mid;
      const V point = hi_evaluated ? secant : mid;
      active &= (point > lo) & (point <= hi);  // no representable progress left
      if (!any(active)) break;
      core::lane_levinson<M, true>(br, bi, active ? point : lo, at);
      ++passes;
      const I pd = active & (at.failed < 0);
      const I failed = active & (at.failed >= 0);
      lo = pd ? point : lo;
      proven = pd ? vmax(proven, vmax(point, at.lower)) : proven;
      for (int k = 0; k <= M; ++k) e_lo[k] = pd ? at.error[k] : e_lo[k];
      const V new_hi = vmin(hi, at.newton);
      hi_evaluated = pd ? (hi_evaluated & (new_hi >= hi)) : hi_evaluated;
      hi_weight = pd ? 0.5f * hi_weight : hi_weight;
      hi = pd ? vmax(new_hi, lo) : hi;
      hi = failed ? point : hi;
      hi_order = failed ? at.failed : hi_order;
      e_hi = failed ? at_order<M>(at.error, at.failed) : e_hi;
      hi_evaluated = failed ? I{} - 1 : hi_evaluated;
      hi_weight = failed ? splat(1.0f) : hi_weight;
      width_history[it % 3] = active ? hi - proven : width_history[it % 3];
    }

    // The update on the verified lower end, less a rounding allowance of the float recursion.
    const V lambda = vmin(proven - 4.0f * kEps * scale, V{});
    // t = (1 + margin)·ε/b_0. raise_b0: b_0' + λ = t·b_0' (ε of the output's b_0, which is what
    // a consumer checking λ_min(B) ≥ ε·b_0 sees). scale_harmonics keeps b_0: b_0 + s·λ = t·b_0.
    const float t = (1.0f + params.margin) * params.relative_epsilon;
    const V target = t * b0;
    I scaled{};
    V s = splat(1.0f);
    if (params.mode == core::BiasMode::scale_harmonics) {
      scaled = solved & (b0 > target) & (lambda < 0.0f);
      const V ratio = (b0 - target) / (lambda < 0.0f ? -lambda : splat(1.0f));
      s = scaled ? vmin(vmax(ratio, V{}), splat(1.0f)) : splat(1.0f);
      for (int j = 1; j <= M; ++j) {
        store(block.re[j], scaled ? br[j] * s : load(block.re[j]));
        store(block.im[j], scaled ? bi[j] * s : load(block.im[j]));
      }
    }
    const I raised = solved & ~scaled;
    const V raised_b0 = -lambda / (1.0f - t);
    store(block.re[0], raised ? raised_b0 : load(block.re[0]));
    store(result.lambda_zero_diagonal, solved ? lambda : V{});
    store(result.lambda_min_after, solved ? (scaled ? b0 + s * lambda : t * raised_b0) : V{});
    store(result.scale, s);
    for (int l = 0; l < kFastBiasLanes; ++l)
      if (solved[l]) result.changed |= 1u << l;
  }
  result.passes = passes;

  // core::bias for the rest (b_0 ≤ 0: ε from the harmonics' own scale).
  for (int l = 0; l < kFastBiasLanes; ++l) {
    if (!(scalar >> l & 1u)) continue;
    std::array<Cf, core::kMaxSize> b{};
    for (int j = 0; j <= M; ++j) b[j] = Cf(block.re[j][l], j == 0 ? 0.0f : block.im[j][l]);
    const float b0_before = b[0].real();
    const auto r =
        core::bias<float>(std::span<Cf>(b.data(), M + 1), params.relative_epsilon, params.mode);
    for (int j = 0; j <= M; ++j) {
      block.re[j][l] = b[j].real();
      if (j > 0) block.im[j][l] = b[j].imag();
    }
    if (r.changed) result.changed |= 1u << l;
    result.lambda_zero_diagonal[l] = r.lambda_min_before - b0_before;
    result.lambda_min_after[l] = r.lambda_min_after;
    result.scale[l] = r.scale;
  }
  result.scalar = scalar;
  return result;
}

}  // namespace

FastBiasLanes fast_bias_block(int m, FastBiasBlock& block, int lanes,
                              const FastBiasParams& params) noexcept {
  lanes = std::clamp(lanes, 0, kFastBiasLanes);
  return fast_bias_lanes(m, block, std::uint32_t((std::uint64_t(1) << lanes) - 1), params);
}

FastBiasLanes fast_bias_lanes(int m, FastBiasBlock& block, std::uint32_t lane_mask,
                              const FastBiasParams& params) noexcept {
  lane_mask &= std::uint32_t((std::uint64_t(1) << kFastBiasLanes) - 1);
  switch (m) {
    case 0:
      return solve<0>(block, lane_mask, params);
    case 1:
      return solve<1>(block, lane_mask, params);
    case 2:
      return solve<2>(block, lane_mask, params);
    case 3:
      return solve<3>(block, lane_mask, params);
    case 4:
      return solve<4>(block, lane_mask, params);
    case 5:
      return solve<5>(block, lane_mask, params);
    case 6:
      return solve<6>(block, lane_mask, params);
    case 7:
      return solve<7>(block, lane_mask, params);
    case 8:
      return solve<8>(block, lane_mask, params);
    default:
      return {};
  }
}

bool fast_bias(int m, std::span<std::array<Cf, core::kMaxSize>> pixels,
               const FastBiasParams& params, std::span<core::BiasResult<float>> results) noexcept {
  if (m < 0 || m > core::kMaxOrder || results.size() != pixels.size()) return false;
  FastBiasBlock block;
  for (std::size_t first = 0; first < pixels.size(); first += kFastBiasLanes) {
    const int lanes = int(std::min<std::size_t>(kFastBiasLanes, pixels.size() - first));
    for (int l = 0; l < lanes; ++l)
      for (int j = 0; j <= m; ++j) {
        block.re[j][l] = pixels[first + l][j].real();
        block.im[j][l] = pixels[first + l][j].imag();
      }
    const FastBiasLanes r = fast_bias_block(m, block, lanes, params);
    for (int l = 0; l < lanes; ++l) {
      core::BiasResult<float>& out = results[first + l];
      out = {};
      out.changed = (r.changed >> l) & 1u;
      const float b0_before = pixels[first + l][0].real();
      for (int j = 0; j <= m; ++j)
        pixels[first + l][j] = Cf(block.re[j][l], j == 0 ? 0.0f : block.im[j][l]);
      if (!out.changed) continue;
      out.lambda_min_before = b0_before + r.lambda_zero_diagonal[l];
      out.lambda_min_after = r.lambda_min_after[l];
      out.scale = r.scale[l];
    }
  }
  return true;
}

}  // namespace tofpipe::calibration
