// Fast float Pisarenko estimate and range (seed 000, Theorem 2, Eq. 4, Sec. 5.1) for the per-pixel
// hot path. Same model, options, statuses and output as pisarenko<float>() / pisarenko_range(),
// computed with an order-specialised implementation: the order m is a template parameter inside
// (loops unrolled, arrays sized m + 1), complex arithmetic is written out on (re, im) pairs (GCC's
// std::complex multiply/divide carry C99 inf/NaN recovery, __mulsc3/__divsc3, which the
// normalised inputs here never need), the Vandermonde powers come from the roots' unit vectors
// instead of sin/cos, and the Gauss–Newton polishing defaults to one step (the reference does 3).
// Rare paths (non-finite or subnormal scale) fall back to the reference pisarenko<float>().
// See docs/conventions.md Sec. 6 for the method; agreement with pisarenko<double> is tested in
// core/tests/pisarenko_fast_test.cpp.
#pragma once

#include <array>
#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/pisarenko_range.hpp"

namespace tofpipe::core {

/// Gauss–Newton steps the fast path uses by default (`PisarenkoOptions::refine_iterations` is
/// honoured; docs/conventions.md Sec. 6a gives the measured speed and accuracy).
inline constexpr int kFastRefineIterations = 1;

/// Options of the fast path: the reference defaults with kFastRefineIterations polishing steps.
inline PisarenkoOptions<float> pisarenko_fast_default_options() noexcept {
  PisarenkoOptions<float> o;
  o.refine_iterations = kFastRefineIterations;
  return o;
}

/// Pisarenko estimate in float, same contract as pisarenko<float>(b, options): λ_min
/// (Cybenko–Van Loan bracket on Levinson of B − λI), order K from the section excess, phases from
/// the roots of the kernel polynomial (Aberth), weights by least squares on Eq. 4 with the same
/// active-set dropping and merging, `options.refine_iterations` Gauss–Newton steps.
/// noexcept, allocation-free, never NaN.
PisarenkoResult<float> pisarenko_fast(
    std::span<const Complex<float>> b,
    const PisarenkoOptions<float>& options = pisarenko_fast_default_options()) noexcept;

/// pisarenko_range(pisarenko_fast(b, estimator), options): direct return, direct/indirect split.
PisarenkoRange<float> pisarenko_range_fast(
    std::span<const Complex<float>> b, const PisarenkoRangeOptions& options = {},
    const PisarenkoOptions<float>& estimator = pisarenko_fast_default_options()) noexcept;

/// Pixels per SIMD pass of pisarenko_fast_batch (lanes of a GCC vector).
inline constexpr int kPisarenkoBatchLanes = 16;

/// pisarenko_fast() of out.size() pixels of order m from SoA moments: re[j][p], im[j][p] (j =
/// 0..m; im[0] may be empty: b₀ is real), kPisarenkoBatchLanes pixels per pass, one per lane
/// (docs/conventions.md Sec. 6b). Each lane follows the per-pixel algorithm; pixels off its common
/// path (not positive definite at shift 0, repeated λ_min, unconverged bracket, rejected
/// closed-form roots, dropped or merged returns, invalid or unusable input) and every pixel of
/// m ≥ 4 are computed by pisarenko_fast() itself. Equal to pisarenko_fast() up to FMA-contraction
/// rounding (pisarenko_batch_test states the tolerance). Returns the number of pixels that took
/// the scalar path, or −1 (nothing written) when a span is shorter than out.
/// noexcept, allocation-free, never NaN.
int pisarenko_fast_batch(
    int m, const std::array<std::span<const float>, kMaxSize>& re,
    const std::array<std::span<const float>, kMaxSize>& im, std::span<PisarenkoResult<float>> out,
    const PisarenkoOptions<float>& estimator = pisarenko_fast_default_options()) noexcept;

/// pisarenko_range(pisarenko_fast_batch(...)) per pixel: out[p] is pisarenko_range_fast of pixel
/// p; fits (≥ out.size()) receives the estimates. Returns as pisarenko_fast_batch.
int pisarenko_range_fast_batch(
    int m, const std::array<std::span<const float>, kMaxSize>& re,
    const std::array<std::span<const float>, kMaxSize>& im, std::span<PisarenkoResult<float>> fits,
    std::span<PisarenkoRange<float>> out, const PisarenkoRangeOptions& options = {},
    const PisarenkoOptions<float>& estimator = pisarenko_fast_default_options()) noexcept;

}  // namespace tofpipe::core
