// Doppler velocity from orthogonal heterodyne / homodyne pairs. The derivation of the exact
// finite-exposure ratio r = −x/(k − x), x = Δf·T, is in doppler.hpp and
// docs/core-baselines-doppler.md.
#include "tofpipe/core/doppler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tofpipe::core {

namespace {

// Stand-in for "infinite" results of the closed forms at their poles; outputs stay finite.
constexpr double kHuge = 1e300;

double distance_to_integer(double x) noexcept {
  return std::fabs(x - std::round(x));
}

bool positive_finite(double x) noexcept {
  return std::isfinite(x) && x > 0.0;
}

}  // namespace

double nearest_orthogonal_frequency(double exposure_s, double target_hz) noexcept {
  if (!positive_finite(exposure_s) || !positive_finite(target_hz)) return 0.0;
  const double cycles = std::max(1.0, std::round(target_hz * exposure_s));
  return cycles / exposure_s;
}

double orthogonal_partner_frequency(double illumination_hz, double exposure_s,
                                    std::int64_t k) noexcept {
  if (!positive_finite(exposure_s)) return 0.0;
  return illumination_hz + static_cast<double>(k) / exposure_s;
}

OrthogonalityCheck check_orthogonal_pair(double sensor_hz, double illumination_hz,
                                         double exposure_s, double tolerance_cycles) noexcept {
  OrthogonalityCheck check;
  if (!positive_finite(sensor_hz) || !positive_finite(illumination_hz) ||
      !positive_finite(exposure_s))
    return check;
  check.offset_cycles = (sensor_hz - illumination_hz) * exposure_s;
  check.k = static_cast<std::int64_t>(std::llround(check.offset_cycles));
  check.residual_cycles = std::max({distance_to_integer(check.offset_cycles),
                                    distance_to_integer(sensor_hz * exposure_s),
                                    distance_to_integer(illumination_hz * exposure_s)});
  check.orthogonal = check.k != 0 && check.residual_cycles <= tolerance_cycles;
  return check;
}

double doppler_ratio_exact(double shift_hz, double exposure_s, std::int64_t k) noexcept {
  const double x = shift_hz * exposure_s;
  const double denominator = static_cast<double>(k) - x;
  if (std::fabs(denominator) < 1.0 / kHuge) return x > 0 ? kHuge : -kHuge;
  return -x / denominator;
}

double doppler_shift_from_ratio_exact(double ratio, double exposure_s, std::int64_t k) noexcept {
  // r(k − x) = −x  ⇒  x (r − 1) = k r  ⇒  x = k r / (r − 1)
  const double denominator = ratio - 1.0;
  const double numerator = static_cast<double>(k) * ratio;
  if (std::fabs(denominator) * kHuge < std::fabs(numerator))
    return (numerator > 0) == (denominator > 0) ? kHuge : -kHuge;
  return numerator / (denominator * exposure_s);
}

double doppler_shift_from_ratio_small(double ratio, double exposure_s, std::int64_t k) noexcept {
  return -static_cast<double>(k) * ratio / exposure_s;
}

double unambiguous_velocity(double illumination_hz, double exposure_s) noexcept {
  if (!positive_finite(illumination_hz) || !positive_finite(exposure_s)) return 0.0;
  return kSpeedOfLight / (2.0 * illumination_hz * exposure_s);
}

// ---- calibration table ----------------------------------------------------------------------

DopplerCalibration::DopplerCalibration(std::span<const double> ratios,
                                       std::span<const double> shifts_hz) {
  if (ratios.size() != shifts_hz.size())
    throw std::invalid_argument("DopplerCalibration: " + std::to_string(ratios.size()) +
                                " ratios but " + std::to_string(shifts_hz.size()) + " shifts");
  if (ratios.size() < 2)
    throw std::invalid_argument("DopplerCalibration: need at least 2 table rows, got " +
                                std::to_string(ratios.size()));
  for (std::size_t i = 0; i < ratios.size(); ++i) {
    if (!std::isfinite(ratios[i]) || !std::isfinite(shifts_hz[i]))
      throw std::invalid_argument("DopplerCalibration: row " + std::to_string(i) +
                                  " is not finite (ratio " + std::to_string(ratios[i]) +
                                  ", shift " + std::to_string(shifts_hz[i]) + " Hz)");
  }
  // Accept either direction of the sweep, store ascending in ratio.
  const bool ascending = ratios[1] > ratios[0];
  for (std::size_t i = 1; i < ratios.size(); ++i) {
    const bool ratio_up = ratios[i] > ratios[i - 1];
    const bool ratio_down = ratios[i] < ratios[i - 1];
    if (!(ascending ? ratio_up : ratio_down))
      throw std::invalid_argument("DopplerCalibration: ratios must be strictly monotone; row " +
                                  std::to_string(i) + " ratio " + std::to_string(ratios[i]) +
                                  " after " + std::to_string(ratios[i - 1]));
    const bool shift_up = shifts_hz[i] > shifts_hz[i - 1];
    const bool shift_down = shifts_hz[i] < shifts_hz[i - 1];
    const bool first_shift_up = shifts_hz[1] > shifts_hz[0];
    if (!(first_shift_up ? shift_up : shift_down))
      throw std::invalid_argument("DopplerCalibration: shifts must be strictly monotone; row " +
                                  std::to_string(i) + " shift " + std::to_string(shifts_hz[i]) +
                                  " Hz after " + std::to_string(shifts_hz[i - 1]) + " Hz");
  }
  ratios_.assign(ratios.begin(), ratios.end());
  shifts_.assign(shifts_hz.begin(), shifts_hz.end());
  if (!ascending) {
    std::reverse(ratios_.begin(), ratios_.end());
    std::reverse(shifts_.begin(), shifts_.end());
  }
}

std::optional<DopplerCalibration::Lookup> DopplerCalibration::lookup(double ratio) const noexcept {
  if (!std::isfinite(ratio) || ratio < ratios_.front() || ratio > ratios_.back())
    return std::nullopt;
  auto upper = std::upper_bound(ratios_.begin(), ratios_.end(), ratio);
  if (upper == ratios_.end()) --upper;  // ratio == last entry
  const std::size_t hi = static_cast<std::size_t>(upper - ratios_.begin());
  const std::size_t lo = hi - 1;
  const double slope = (shifts_[hi] - shifts_[lo]) / (ratios_[hi] - ratios_[lo]);
  return Lookup{shifts_[lo] + slope * (ratio - ratios_[lo]), slope};
}

// ---- the estimator --------------------------------------------------------------------------

DopplerEstimator::DopplerEstimator(const DopplerConfig& config,
                                   std::optional<DopplerCalibration> calibration)
    : config_(config), calibration_(std::move(calibration)) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("DopplerEstimator: " + what);
  };
  if (!positive_finite(config.illumination_frequency_hz))
    fail("illumination_frequency_hz must be > 0, got " +
         std::to_string(config.illumination_frequency_hz));
  if (!positive_finite(config.exposure_s))
    fail("exposure_s must be > 0, got " + std::to_string(config.exposure_s));
  if (config.offset_cycles == 0)
    fail("offset_cycles k must be non-zero (k = 0 is homodyne, not heterodyne)");
  if (!(config.max_shift_cycles > 0.0 && config.max_shift_cycles <= 1.0))
    fail("max_shift_cycles must be in (0, 1] (|Δf·T| < 1 is the unambiguous interval), got " +
         std::to_string(config.max_shift_cycles));
  if (!(config.min_homodyne >= 0.0) || !(config.sigma_homodyne >= 0.0) ||
      !(config.sigma_heterodyne >= 0.0))
    fail("min_homodyne, sigma_homodyne and sigma_heterodyne must be >= 0");
  sensor_frequency_ = orthogonal_partner_frequency(config.illumination_frequency_hz,
                                                   config.exposure_s, config.offset_cycles);
  const OrthogonalityCheck check =
      check_orthogonal_pair(sensor_frequency_, config.illumination_frequency_hz, config.exposure_s,
                            config.orthogonality_tolerance_cycles);
  if (!check.orthogonal)
    fail("f_g = " + std::to_string(config.illumination_frequency_hz) +
         " Hz is not orthogonal to T = " + std::to_string(config.exposure_s) +
         " s (f_g·T off an integer by " + std::to_string(check.residual_cycles) +
         " cycles); nearest is " +
         std::to_string(
             nearest_orthogonal_frequency(config.exposure_s, config.illumination_frequency_hz)) +
         " Hz");
  velocity_per_shift_ = kSpeedOfLight / (2.0 * config.illumination_frequency_hz);
  velocity_bound_ = config.max_shift_cycles / config.exposure_s * velocity_per_shift_;
}

template <class T>
VelocityEstimate<T> DopplerEstimator::from_ratio(double ratio, double sigma_ratio) const noexcept {
  VelocityEstimate<T> out;
  const double exposure = config_.exposure_s;
  const double k = static_cast<double>(config_.offset_cycles);
  double shift_hz = 0;
  double shift_per_ratio = 0;  // dΔf/dr [Hz]
  bool inside = true;
  if (calibration_) {
    const auto hit = calibration_->lookup(ratio);
    if (hit) {
      shift_hz = hit->shift_hz;
      shift_per_ratio = hit->slope_hz_per_ratio;
    } else {
      // Outside the measured sweep: report the nearest table end, flagged.
      inside = false;
      const double edge = std::isfinite(ratio) ? std::clamp(ratio, calibration_->min_ratio(),
                                                            calibration_->max_ratio())
                                               : calibration_->min_ratio();
      const auto at_edge = calibration_->lookup(edge);
      shift_hz = at_edge ? at_edge->shift_hz : 0.0;
      shift_per_ratio = at_edge ? at_edge->slope_hz_per_ratio : 0.0;
    }
  } else {
    shift_hz = doppler_shift_from_ratio_exact(ratio, exposure, config_.offset_cycles);
    const double r_minus_1 = ratio - 1.0;
    // dx/dr = −k/(r − 1)²
    shift_per_ratio = r_minus_1 != 0.0 ? -k / (r_minus_1 * r_minus_1 * exposure) : kHuge;
  }
  const double shift_cycles = shift_hz * exposure;
  const double bound_hz = config_.max_shift_cycles / exposure;
  if (!inside || !(std::fabs(shift_cycles) < config_.max_shift_cycles)) {
    shift_hz = std::clamp(shift_hz, -bound_hz, bound_hz);
    out.status = PixelStatus::ambiguous;
  } else {
    out.status = PixelStatus::ok;
  }
  const double sigma_v =
      std::min(std::fabs(shift_per_ratio) * sigma_ratio * velocity_per_shift_, kHuge);
  out.ratio = T(std::clamp(ratio, -1e30, 1e30));
  out.doppler_shift = T(shift_hz);
  out.velocity = T(shift_hz * velocity_per_shift_);
  out.sigma_velocity = T(std::min(sigma_v, 1e30));
  if (!std::isfinite(out.sigma_velocity)) out.sigma_velocity = std::numeric_limits<T>::max();
  return out;
}

template <class T>
VelocityEstimate<T> DopplerEstimator::estimate(T heterodyne, T homodyne) const noexcept {
  if (!std::isfinite(heterodyne) || !std::isfinite(homodyne)) {
    VelocityEstimate<T> out;
    out.status = PixelStatus::invalid_measurement;
    return out;
  }
  const double het = heterodyne, hom = homodyne;
  if (!(std::fabs(hom) > config_.min_homodyne) || hom == 0.0) return {};  // no_signal
  const double ratio = het / hom;
  // σ_r² = (σ_H² + r² σ_E²) / E²  (first order, independent noise)
  const double sigma_ratio =
      std::sqrt(config_.sigma_heterodyne * config_.sigma_heterodyne +
                ratio * ratio * config_.sigma_homodyne * config_.sigma_homodyne) /
      std::fabs(hom);
  if (!std::isfinite(ratio)) return {};
  return from_ratio<T>(ratio, std::isfinite(sigma_ratio) ? sigma_ratio : kHuge);
}

template <class T>
VelocityEstimate<T> DopplerEstimator::estimate_pair(T heterodyne_0, T homodyne_0, T heterodyne_90,
                                                    T homodyne_90) const noexcept {
  if (!std::isfinite(heterodyne_0) || !std::isfinite(homodyne_0) || !std::isfinite(heterodyne_90) ||
      !std::isfinite(homodyne_90)) {
    VelocityEstimate<T> out;
    out.status = PixelStatus::invalid_measurement;
    return out;
  }
  const double h0 = heterodyne_0, e0 = homodyne_0, h90 = heterodyne_90, e90 = homodyne_90;
  const double homodyne_norm = std::hypot(e0, e90);
  if (!(homodyne_norm > config_.min_homodyne) || homodyne_norm == 0.0) return {};  // no_signal
  // Scale by the norm first so squares of huge finite inputs cannot overflow.
  const double u0 = e0 / homodyne_norm, u90 = e90 / homodyne_norm;
  const double ratio = (h0 * u0 + h90 * u90) / homodyne_norm;
  // N = Σ H_i E_i, D = Σ E_i²:  ∂r/∂H_i = E_i/D, ∂r/∂E_i = (H_i − 2 r E_i)/D.
  const double sh = config_.sigma_heterodyne, se = config_.sigma_homodyne;
  const double g0 = (h0 / homodyne_norm - 2.0 * ratio * u0) / homodyne_norm;
  const double g90 = (h90 / homodyne_norm - 2.0 * ratio * u90) / homodyne_norm;
  const double var_ratio =
      sh * sh / (homodyne_norm * homodyne_norm) + se * se * (g0 * g0 + g90 * g90);
  const double sigma_ratio = std::sqrt(var_ratio);
  if (!std::isfinite(ratio)) return {};
  return from_ratio<T>(ratio, std::isfinite(sigma_ratio) ? sigma_ratio : kHuge);
}

template <class T>
VelocityEstimate<T> DopplerEstimator::estimate_small_shift(T heterodyne,
                                                           T homodyne) const noexcept {
  VelocityEstimate<T> out;
  if (!std::isfinite(heterodyne) || !std::isfinite(homodyne)) {
    out.status = PixelStatus::invalid_measurement;
    return out;
  }
  const double hom = homodyne;
  if (!(std::fabs(hom) > config_.min_homodyne) || hom == 0.0) return out;
  const double ratio = double(heterodyne) / hom;
  if (!std::isfinite(ratio)) return out;
  double shift_hz =
      doppler_shift_from_ratio_small(ratio, config_.exposure_s, config_.offset_cycles);
  const double bound_hz = config_.max_shift_cycles / config_.exposure_s;
  out.status = std::fabs(shift_hz) < bound_hz ? PixelStatus::ok : PixelStatus::ambiguous;
  shift_hz = std::clamp(shift_hz, -bound_hz, bound_hz);
  const double sigma_ratio =
      std::sqrt(config_.sigma_heterodyne * config_.sigma_heterodyne +
                ratio * ratio * config_.sigma_homodyne * config_.sigma_homodyne) /
      std::fabs(hom);
  out.ratio = T(std::clamp(ratio, -1e30, 1e30));
  out.doppler_shift = T(shift_hz);
  out.velocity = T(shift_hz * velocity_per_shift_);
  const double sigma_v = std::fabs(double(config_.offset_cycles)) / config_.exposure_s *
                         sigma_ratio * velocity_per_shift_;
  out.sigma_velocity = T(std::isfinite(sigma_v) ? std::min(sigma_v, 1e30) : 1e30);
  if (!std::isfinite(out.sigma_velocity)) out.sigma_velocity = std::numeric_limits<T>::max();
  return out;
}

bool DopplerEstimator::estimate_batch(std::span<const float> heterodyne,
                                      std::span<const float> homodyne, std::span<float> velocity,
                                      std::span<float> sigma_velocity,
                                      std::span<std::uint8_t> status) const noexcept {
  const std::size_t n = heterodyne.size();
  if (homodyne.size() != n || velocity.size() != n || sigma_velocity.size() != n ||
      status.size() != n)
    return false;
  for (std::size_t i = 0; i < n; ++i) {
    const VelocityEstimate<float> e = estimate<float>(heterodyne[i], homodyne[i]);
    velocity[i] = e.velocity;
    sigma_velocity[i] = e.sigma_velocity;
    status[i] = static_cast<std::uint8_t>(e.status);
  }
  return true;
}

bool DopplerEstimator::estimate_pair_batch(std::span<const float> heterodyne_0,
                                           std::span<const float> homodyne_0,
                                           std::span<const float> heterodyne_90,
                                           std::span<const float> homodyne_90,
                                           std::span<float> velocity,
                                           std::span<float> sigma_velocity,
                                           std::span<std::uint8_t> status) const noexcept {
  const std::size_t n = heterodyne_0.size();
  if (homodyne_0.size() != n || heterodyne_90.size() != n || homodyne_90.size() != n ||
      velocity.size() != n || sigma_velocity.size() != n || status.size() != n)
    return false;
  for (std::size_t i = 0; i < n; ++i) {
    const VelocityEstimate<float> e =
        estimate_pair<float>(heterodyne_0[i], homodyne_0[i], heterodyne_90[i], homodyne_90[i]);
    velocity[i] = e.velocity;
    sigma_velocity[i] = e.sigma_velocity;
    status[i] = static_cast<std::uint8_t>(e.status);
  }
  return true;
}

#define TOFPIPE_DOPPLER_INSTANTIATE(T)                                                        \
  template VelocityEstimate<T> DopplerEstimator::estimate<T>(T, T) const noexcept;            \
  template VelocityEstimate<T> DopplerEstimator::estimate_pair<T>(T, T, T, T) const noexcept; \
  template VelocityEstimate<T> DopplerEstimator::estimate_small_shift<T>(T, T) const noexcept;

TOFPIPE_DOPPLER_INSTANTIATE(float)
TOFPIPE_DOPPLER_INSTANTIATE(double)
#undef TOFPIPE_DOPPLER_INSTANTIATE

}  // namespace tofpipe::core
