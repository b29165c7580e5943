// Range and direct/indirect separation from the Pisarenko estimate (seed 000, Sec. 5.1, 5.3):
// the direct return is the first return (smallest phase in [0, 2π), i.e. smallest time of
// flight) whose weight is at least relative_threshold × the largest weight; its weight is the
// direct amplitude and the sum of the other weights is the indirect amplitude. The uniform part
// (mass λ_min = 2π × uniform density) is diffuse light: by default reported separately, optionally
// counted as indirect; direct + indirect + (uniform unless counted) = b₀ − (dropped weights).
#pragma once

#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::core {

struct PisarenkoRangeOptions {
  double relative_threshold = 0.1;   ///< in (0, 1]; default as kDefaultRangeThreshold (mese_range)
  double base_frequency_hz = 0;      ///< f [Hz] for range [m] = c φ / (4π f); 0 → range_m = 0
  bool uniform_is_indirect = false;  ///< add the uniform part's mass to `indirect`
};

template <class T>
struct PisarenkoRange {
  PixelStatus status = PixelStatus::bad_parameter;
  T phase_rad = 0;        ///< φ of the direct return [rad] in [0, 2π)
  T range_m = 0;          ///< c φ / (4π f) [m]
  T direct = 0;           ///< weight of the direct return (units of b)
  T indirect = 0;         ///< sum of the other weights (+ uniform mass if uniform_is_indirect)
  T uniform = 0;          ///< mass of the uniform part, λ_min (units of b)
  int direct_index = -1;  ///< index into PisarenkoResult::phase
  int returns = 0;        ///< returns reported by the estimate
};

/// From an estimate already computed. Status: bad_parameter (threshold ∉ (0, 1]); the estimate's
/// status when it is no_signal or bad_parameter (outputs 0); no_return when it has no return;
/// otherwise the estimate's status (ok, merged_returns, or — with bounded outputs still filled —
/// invalid_measurement / numerical_failure).
template <class T>
PisarenkoRange<T> pisarenko_range(const PisarenkoResult<T>& estimate,
                                  const PisarenkoRangeOptions& options = {}) noexcept;

/// Runs pisarenko(b, estimator) first.
template <class T>
PisarenkoRange<T> pisarenko_range(std::span<const Complex<T>> b,
                                  const PisarenkoRangeOptions& options = {},
                                  const PisarenkoOptions<T>& estimator = {}) noexcept;

}  // namespace tofpipe::core
