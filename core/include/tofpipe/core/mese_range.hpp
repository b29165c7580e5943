// Range from the MESE (seed 000, Sec. 5.3): the first local maximum of h above a threshold.
//
// Local maxima of h are the local minima of the normalised denominator D̃(φ) = |Σ p_k e^{−ikφ}|²
// (p = b₀ q, mese.hpp; D̃ = b₀² D has the same extrema and is O(1) whatever the scale of b).
// Critical points solve
//   Σ_j Σ_k conj(p_j) p_k (j − k) z^{m+j−k} = 0,   z = e^{iφ}   (= z^m D̃'(φ) / i)
// a degree-2m polynomial whose roots on the unit circle are the critical points.
//
// "First" is the smallest phase in [0, 2π) (smallest time of flight) whose peak density is at
// least relative_threshold × the largest peak density.
//
// Two variants that agree (mese_range_test: 10⁵ random pixels):
//   EXACT (double): polynomial_roots on the degree-2m polynomial, roots with | |z| − 1 | < 1e-3,
//                   Newton on D'(φ) = 0, keep D'' > 0.
//   FAST (float or double): D sampled on a fixed grid of 16m phases (16 samples per period of the
//                   top harmonic), each discrete minimum refined inside its two-cell bracket by
//                   safeguarded Newton on D' (bisection on the sign of D' when Newton leaves the
//                   bracket); all minima of a pixel (or, batched, of several pixels) at once in
//                   SIMD lanes. No root finder, no allocation. Two peaks closer than about one
//                   grid cell (2π/16m) can merge into one: the residual disagreement with EXACT.
#pragma once

#include <array>
#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::core {

/// Default relative threshold: a peak counts as a return if its density is ≥ 10 % of the highest
/// peak (weak inter-reflection bumps stay below; a direct return dimmer than a tenth of the
/// strongest indirect one is ignored).
inline constexpr double kDefaultRangeThreshold = 0.1;

struct MeseRangeOptions {
  double relative_threshold = kDefaultRangeThreshold;  ///< in (0, 1]
  double base_frequency_hz = 0;  ///< f [Hz] for range [m] = c φ / (4π f); 0 → range_m = 0
};

template <class T>
struct MeseRange {
  PixelStatus status = PixelStatus::bad_parameter;
  T phase_rad = 0;                             ///< φ of the chosen peak [rad] in [0, 2π)
  T range_m = 0;                               ///< c φ / (4π f) [m]
  T peak_density = 0;                          ///< h at the chosen peak [1/rad · units of b]
  T max_density = 0;                           ///< highest peak density
  int peak_count = 0;                          ///< number of local maxima found (≤ m)
  std::array<T, kMaxOrder> peak_phase{};       ///< ascending, [rad]
  std::array<T, kMaxOrder> peak_density_of{};  ///< h at peak_phase
};

/// Coefficients c[0..2m] of the critical-point polynomial Σ c_n z^n above. Returns 2m.
int mese_critical_polynomial(const MeseModel<double>& model,
                             std::span<Complex<double>, 2 * kMaxOrder + 1> coeffs) noexcept;

/// D̃(φ), D̃'(φ), D̃''(φ) from the cos/sin coefficients (normalised, mese.hpp).
template <class T>
void mese_denominator_derivatives(const MeseModel<T>& model, T phase_rad, T& d, T& d1,
                                  T& d2) noexcept;

/// EXACT variant. Status: the model's status if not ok/biased (range 0); bad_parameter for a
/// threshold outside (0, 1]; no_return if no peak (uniform density); numerical_failure if the
/// root finder failed (then the FAST search in double gives the answer).
MeseRange<double> mese_range_exact(const MeseModel<double>& model,
                                   const MeseRangeOptions& options = {}) noexcept;

/// FAST variant (instantiated for float and double).
template <class T>
MeseRange<T> mese_range_fast(const MeseModel<T>& model,
                             const MeseRangeOptions& options = {}) noexcept;

/// FAST variant for many pixels (float): results[p] = mese_range_fast(models[p], options) up to
/// rounding (one more Newton step may run for a peak), but the Newton refinement packs the
/// sampled minima of consecutive pixels of the same order into one set of SIMD lanes, which hides
/// its latency (the per-pixel call refines one pixel's minima together). Returns false, writing
/// nothing, if the spans differ in length. Allocation-free.
bool mese_range_fast_batch(std::span<const MeseModel<float>> models,
                           const MeseRangeOptions& options,
                           std::span<MeseRange<float>> results) noexcept;

}  // namespace tofpipe::core
