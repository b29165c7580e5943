// Per-pixel status: why a pixel's result is what it is. Bad physics is flagged here, never
// thrown and never turned into NaN (house rule).
#pragma once

#include <cstdint>
#include <string_view>

namespace tofpipe::core {

enum class PixelStatus : std::uint8_t {
  ok = 0,
  invalid_measurement = 1,  ///< B not positive semi-definite (Prop. 1) and not repaired
  biased = 2,     ///< B was indefinite or too close to singular; b0 or b1..m adjusted (Sec. 4.3)
  saturated = 3,  ///< a raw bucket hit full well / ADC maximum
  no_signal = 4,  ///< b0 (or amplitude) below the noise floor
  no_return = 5,  ///< valid data but no return above the relative threshold
  merged_returns = 6,     ///< returns closer than the resolution; reported as one
  ambiguous = 7,          ///< e.g. unwrapping / velocity beyond the unambiguous bound
  numerical_failure = 8,  ///< a solver did not converge; output replaced by a bounded fallback
  outlier = 9,            ///< take rejected as outlier (calibration)
  bad_parameter = 10,     ///< caller passed m or a threshold out of range
};

constexpr std::string_view to_string(PixelStatus s) noexcept {
  switch (s) {
    case PixelStatus::ok:
      return "ok";
    case PixelStatus::invalid_measurement:
      return "invalid_measurement";
    case PixelStatus::biased:
      return "biased";
    case PixelStatus::saturated:
      return "saturated";
    case PixelStatus::no_signal:
      return "no_signal";
    case PixelStatus::no_return:
      return "no_return";
    case PixelStatus::merged_returns:
      return "merged_returns";
    case PixelStatus::ambiguous:
      return "ambiguous";
    case PixelStatus::numerical_failure:
      return "numerical_failure";
    case PixelStatus::outlier:
      return "outlier";
    case PixelStatus::bad_parameter:
      return "bad_parameter";
  }
  return "unknown";
}

}  // namespace tofpipe::core
