// Biasing (seed 000 Sec. 4.3, Sec. 6: λ_min(B) ≥ ε, ε = relative_epsilon·b_0) for many pixels at
// once, fast and with a guaranteed result: the calibration node's batch replacement of
// core::bias_batch.
//
// Same decision as core::bias<float> (B = b_0·I + A₀, λ_min(B) = b_0 + λ_min(A₀)): unchanged if
// B − ε·I is positive definite (one Levinson pass, Prop. 1). The update, with t = (1 +
// margin)·ε/b_0 (ε/b_0 = relative_epsilon) and λ_lo a *verified* lower bound of λ_min(A₀) (A₀ −
// λ_lo·I passed Levinson as positive definite, less a rounding allowance of 4 float ulps of
// 2Σ|b_j|):
//   raise_b0         b_0' = −λ_lo / (1 − t)         ⇒ λ_min(B') ≥ t·b_0'  (ε of the OUTPUT b_0)
//   scale_harmonics  s = (b_0 − t·b_0) / (−λ_lo)     ⇒ λ_min(B') ≥ t·b_0   (b_0 kept)
// so the output satisfies λ_min(B') ≥ (1 + margin)·relative_epsilon·b_0' for the b_0' it carries —
// what a consumer that re-checks the biasing sees. core::bias instead uses the bracket midpoint
// and ε of the input b_0 (raise_b0: b_0' = ε_in − λ), which sits up to a rounding error below ε
// and below relative_epsilon·b_0' when b_0 rose; the two b_0' differ by relative_epsilon·(b_0' −
// b_0).
//
// The eigen solve (Cybenko & Van Loan: the prediction errors of B − λI count the eigenvalues
// below λ; Newton upper bound, Illinois secant on the failing order, bisection safeguard) runs
// kFastBiasLanes pixels per Levinson pass, the whole bracket control vectorised too, and stops at
// a relative bracket width of kFastBiasTolerance (core::min_eigen iterates to 4 float ulps of the
// Gershgorin scale). The first bracket is [ −1.05·b_0, ε − b_0 ] (then −1.5·b_0, then Gershgorin,
// for the lower end): the failed test point is the upper end, and a pixel that needs biasing has
// λ_min(B) ≈ 0, i.e. λ_min(A₀) ≈ −b_0. Every positive-definite pass also gives a proven lower
// bound, x + 1/Σ_k ‖a_k‖²/E_k (Newton from the left on det(A₀ − λI) = Π_k E_k, dE_k/dλ = −‖a_k‖²).
//
// Each lane's iteration depends only on its own pixel (inactive lanes are frozen), so the result
// of a pixel does not depend on which other pixels share its block: bit-identical for any split
// of a frame into blocks or threads.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::calibration {

/// Pixels per SIMD block (one AVX-512 register of floats).
inline constexpr int kFastBiasLanes = 16;
/// Relative bracket width on λ_min(A₀) at which the solve stops (the output matches core::bias
/// within ~4e-5 relative on λ_min(A₀), the requirement being 1e-4).
inline constexpr float kFastBiasTolerance = 3e-5f;
/// Default margin: biased pixels get λ_min(B) ≥ (1 + margin)·ε.
inline constexpr float kFastBiasMargin = 1e-4f;

/// kFastBiasLanes pixels, planar: Re b_j of lane l = re[j][l]. b_0 real (im[0] ignored).
struct FastBiasBlock {
  alignas(64) std::array<std::array<float, kFastBiasLanes>, core::kMaxSize> re{};
  alignas(64) std::array<std::array<float, kFastBiasLanes>, core::kMaxSize> im{};
};

/// Per lane of one block.
struct FastBiasLanes {
  std::uint32_t changed = 0;  ///< bit l: lane l was biased
  std::uint32_t scalar = 0;   ///< bit l: lane l went through core::bias (b_0 ≤ 0 etc.)
  int passes = 0;             ///< Levinson passes of the block (all lanes together)
  std::array<float, kFastBiasLanes> lambda_zero_diagonal{};  ///< λ_lo (changed lanes)
  std::array<float, kFastBiasLanes> lambda_min_after{};      ///< (1 + margin)·ε (changed lanes)
  std::array<float, kFastBiasLanes> scale{};                 ///< s applied to b_1..b_m, else 1
};

struct FastBiasParams {
  float relative_epsilon = float(core::kDefaultRelativeBias);  ///< ε / b_0
  core::BiasMode mode = core::BiasMode::raise_b0;
  float margin = kFastBiasMargin;  ///< ≥ 0
};

/// Biases the first `lanes` (1..kFastBiasLanes) pixels of `block` in place (the others are
/// ignored). Non-finite lanes are left alone and are not `changed` (as core::bias); lanes with
/// b_0 ≤ 0 or whose Gershgorin start fails take core::bias<float> (`scalar`). m in 0..kMaxOrder
/// (else nothing is done). noexcept, allocation-free.
FastBiasLanes fast_bias_block(int m, FastBiasBlock& block, int lanes,
                              const FastBiasParams& params) noexcept;
/// The same for the lanes whose bit is set in lane_mask (bit l = lane l); the other lanes are not
/// read for the result and stay as they are, so a block loaded from 16 consecutive pixels can be
/// written back whole.
FastBiasLanes fast_bias_lanes(int m, FastBiasBlock& block, std::uint32_t lane_mask,
                              const FastBiasParams& params) noexcept;

/// The same for pixels stored per pixel (b[0..m] each), results as core::bias_batch's
/// (lambda_min_before = b_0 + λ_lo for changed pixels). Returns false for m outside 0..kMaxOrder
/// or results.size() != pixels.size().
bool fast_bias(int m, std::span<std::array<core::Complex<float>, core::kMaxSize>> pixels,
               const FastBiasParams& params, std::span<core::BiasResult<float>> results) noexcept;

}  // namespace tofpipe::calibration
