// Pisarenko range and direct/indirect separation (seed 000, Sec. 5.1).
#include "tofpipe/core/pisarenko_range.hpp"

#include <algorithm>
#include <cmath>

namespace tofpipe::core {

template <class T>
PisarenkoRange<T> pisarenko_range(const PisarenkoResult<T>& estimate,
                                  const PisarenkoRangeOptions& options) noexcept {
  PisarenkoRange<T> out;
  if (!(options.relative_threshold > 0 && options.relative_threshold <= 1)) return out;
  if (estimate.status == PixelStatus::no_signal || estimate.status == PixelStatus::bad_parameter) {
    out.status = estimate.status;
    return out;
  }
  const int count = std::clamp(estimate.count, 0, kMaxOrder);
  out.returns = count;
  out.uniform =
      std::isfinite(estimate.uniform_lambda) ? std::max(estimate.uniform_lambda, T(0)) : T(0);
  T largest = 0;
  T total = 0;
  for (int k = 0; k < count; ++k) {
    const T w = std::isfinite(estimate.weight[k]) ? std::max(estimate.weight[k], T(0)) : T(0);
    largest = std::max(largest, w);
    total += w;
  }
  if (count == 0 || !(largest > 0)) {
    out.status = PixelStatus::no_return;
    out.indirect = options.uniform_is_indirect ? out.uniform : T(0);
    return out;
  }
  // The estimate lists phases ascending in [0, 2π); search by phase anyway so the rule does not
  // depend on that ordering.
  const T threshold = static_cast<T>(options.relative_threshold) * largest;
  int chosen = -1;
  for (int k = 0; k < count; ++k) {
    const T w = std::isfinite(estimate.weight[k]) ? estimate.weight[k] : T(0);
    if (w >= threshold && std::isfinite(estimate.phase[k]) &&
        (chosen < 0 || estimate.phase[k] < estimate.phase[chosen]))
      chosen = k;
  }
  if (chosen < 0) {
    out.status = PixelStatus::no_return;
    return out;
  }
  out.direct_index = chosen;
  T phase = std::fmod(estimate.phase[chosen], T(kTwoPi));
  if (phase < 0) phase += T(kTwoPi);
  out.phase_rad = phase;
  out.direct = std::max(estimate.weight[chosen], T(0));
  out.indirect = total - out.direct + (options.uniform_is_indirect ? out.uniform : T(0));
  out.range_m = options.base_frequency_hz > 0
                    ? static_cast<T>(phase_to_range(phase, options.base_frequency_hz))
                    : T(0);
  out.status = estimate.status;
  return out;
}

template <class T>
PisarenkoRange<T> pisarenko_range(std::span<const Complex<T>> b,
                                  const PisarenkoRangeOptions& options,
                                  const PisarenkoOptions<T>& estimator) noexcept {
  return pisarenko_range(pisarenko<T>(b, estimator), options);
}

template PisarenkoRange<float> pisarenko_range<float>(const PisarenkoResult<float>&,
                                                      const PisarenkoRangeOptions&) noexcept;
template PisarenkoRange<double> pisarenko_range<double>(const PisarenkoResult<double>&,
                                                        const PisarenkoRangeOptions&) noexcept;
template PisarenkoRange<float> pisarenko_range<float>(std::span<const Complex<float>>,
                                                      const PisarenkoRangeOptions&,
                                                      const PisarenkoOptions<float>&) noexcept;
template PisarenkoRange<double> pisarenko_range<double>(std::span<const Complex<double>>,
                                                        const PisarenkoRangeOptions&,
                                                        const PisarenkoOptions<double>&) noexcept;

}  // namespace tofpipe::core
