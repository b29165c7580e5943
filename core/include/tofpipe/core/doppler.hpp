// Doppler (radial velocity) math for orthogonal heterodyne / homodyne pairs (seed 002, Eqs. 6–8;
// derivation in docs/core-baselines-doppler.md).
//
// Model. Light source at f_g, a return of amplitude α at depth phase θ moving radially with
// velocity v (v > 0: approaching, i.e. range decreasing), so its light arrives Doppler-shifted by
//    Δf = 2·v·f_g / c                                                          [Hz]
//    s(t) = α·cos(2π(f_g + Δf)t − θ) + β                (β: ambient + DC of the source)
// Two sensors integrate s over the same exposure t ∈ [0, T] (references phase-aligned at t = 0):
//    homodyne    E_ψ = ∫₀ᵀ cos(2π f_g t + ψ)·s(t) dt
//    heterodyne  H_ψ = ∫₀ᵀ cos(2π f_f t + ψ)·s(t) dt,    f_f = f_g + k/T, k ∈ ℤ \ {0}
// (Eq. 6: f_g·T and f_f·T are integers, so β integrates to exactly 0 in both.) Dropping the
// sum-frequency terms (relative size ~1/(4π f_g T), ~1e-6 at 30 MHz, 2 ms) and writing
// x = Δf·T (cycles of Doppler drift per exposure), χ = ψ + θ:
//    ∫₀ᵀ cos(2πνt + χ) dt = [sin(2πνT + χ) − sin χ] / (2πν)
//    homodyne ν = −Δf:          2πνT = −2πx            → numerator sin(χ − 2πx) − sin χ
//    heterodyne ν = k/T − Δf:   2πνT = 2πk − 2πx       → the SAME numerator (k is an integer)
// so the numerator — the only place the depth phase θ enters — cancels in the ratio:
//    r = H/E = (−Δf)/(k/T − Δf) = −x / (k − x)          (exact for any x, any θ)
//    x = Δf·T = k·r / (r − 1),   v = c·Δf / (2 f_g)
// Small-shift approximation (seed 002 Eq. 8): r ≈ −Δf/(f_f − f_g) = −x/k.
// Unambiguous bound: E = (αT/2)·cos(χ − πx)·sinc(x) and H = −(αT/2)·cos(χ − πx)·sin(πx)/(π(k−x))
// (sinc(x) = sin(πx)/(πx)). At x = ±1 both vanish for every depth phase (0/0: no information),
// for k = 1 it is also the pole of r, and |x| ≥ 1 means the return drifted by a full modulation
// cycle (c/(2f_g) in range) during the exposure. So the usable interval is |Δf·T| < 1, i.e.
//    |v| < c / (2·f_g·T)        (2537 m/s at 30 MHz, 1.97 ms)
// Between, r is strictly monotone (dr/dx = −k/(k − x)²), so it is invertible there; beyond it the
// core flags `ambiguous`. The factor cos(χ − πx) is why one homodyne/heterodyne pair fails where
// the depth phase is near ±90°: a second pair at ψ + 90° gives −sin(χ − πx) instead, and
//    r = (H₀E₀ + H₉₀E₉₀) / (E₀² + E₉₀²)           (least squares, E₀² + E₉₀² = (αT/2)² sinc²x)
// is independent of the depth phase. Harmonics in a real (non-sinusoidal) modulation break the
// exact cancellation; a measured monotone table r → Δf (frequency sweep, seed 002 Fig. 5 right)
// replaces the closed form through DopplerCalibration.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::core {

// ---- orthogonal frequencies (Eq. 6) ---------------------------------------------------------

/// The frequency [Hz] nearest to target_hz with an integer number (≥ 1) of cycles in the
/// exposure exposure_s [s]: round(f·T)/T. 0 if the inputs are not positive and finite.
double nearest_orthogonal_frequency(double exposure_s, double target_hz) noexcept;

/// f_f = f_g + k/T [Hz]: the sensor frequency k cycles per exposure away from f_g.
double orthogonal_partner_frequency(double illumination_hz, double exposure_s,
                                    std::int64_t k) noexcept;

struct OrthogonalityCheck {
  bool orthogonal = false;   ///< both f·T integral and (f_f − f_g)·T = k ≠ 0 within tolerance
  std::int64_t k = 0;        ///< nearest integer offset in cycles per exposure
  double offset_cycles = 0;  ///< (f_f − f_g)·T, unrounded
  double residual_cycles = 0;  ///< largest distance of f_g·T, f_f·T, (f_f − f_g)·T from integers
};
/// Checks Eq. 6 for a sensor/illumination pair and exposure T [s].
OrthogonalityCheck check_orthogonal_pair(double sensor_hz, double illumination_hz,
                                         double exposure_s,
                                         double tolerance_cycles = 1e-6) noexcept;

// ---- closed forms ---------------------------------------------------------------------------

/// Δf = 2 v f_g / c [Hz] for radial velocity v [m/s] (> 0 approaching).
constexpr double doppler_shift_hz(double velocity_mps, double illumination_hz) noexcept {
  return 2.0 * velocity_mps * illumination_hz / kSpeedOfLight;
}
/// v = c Δf / (2 f_g) [m/s].
constexpr double velocity_from_doppler_shift(double shift_hz, double illumination_hz) noexcept {
  return kSpeedOfLight * shift_hz / (2.0 * illumination_hz);
}
/// Exact ratio r = −x/(k − x), x = Δf·T. (x = k is the pole; returns ±huge finite there.)
double doppler_ratio_exact(double shift_hz, double exposure_s, std::int64_t k) noexcept;
/// Exact inverse Δf = k·r / (T·(r − 1)) [Hz]. (r = 1 ↔ x = ∞; returns ±huge finite there.)
double doppler_shift_from_ratio_exact(double ratio, double exposure_s, std::int64_t k) noexcept;
/// Small-shift approximation (seed 002 Eq. 8): Δf ≈ −k·r / T [Hz].
double doppler_shift_from_ratio_small(double ratio, double exposure_s, std::int64_t k) noexcept;
/// The unambiguous velocity bound c / (2 f_g T) [m/s] (|Δf·T| < 1).
double unambiguous_velocity(double illumination_hz, double exposure_s) noexcept;

// ---- calibration hook -----------------------------------------------------------------------

/// A measured strictly monotone table ratio → Doppler shift [Hz] (e.g. a sweep of the light
/// source frequency with the sensor fixed, seed 002 Fig. 5 right), applied by linear
/// interpolation. Built at setup (allocates, validates, throws std::invalid_argument).
class DopplerCalibration {
 public:
  DopplerCalibration(std::span<const double> ratios, std::span<const double> shifts_hz);
  /// Δf [Hz] and dΔf/dr at ratio r; nullopt outside the table (then: ambiguous).
  struct Lookup {
    double shift_hz;
    double slope_hz_per_ratio;
  };
  std::optional<Lookup> lookup(double ratio) const noexcept;
  std::size_t size() const noexcept { return ratios_.size(); }
  double min_ratio() const noexcept { return ratios_.front(); }
  double max_ratio() const noexcept { return ratios_.back(); }

 private:
  std::vector<double> ratios_;  // ascending
  std::vector<double> shifts_;  // matched to ratios_
};

// ---- the estimator --------------------------------------------------------------------------

struct DopplerConfig {
  double illumination_frequency_hz = 0;  ///< f_g [Hz]; f_g·T must be an integer (Eq. 6)
  double exposure_s = 0;                 ///< T [s]
  std::int64_t offset_cycles = 1;        ///< k: f_f = f_g + k/T (k ≠ 0)
  /// |Δf·T| at or beyond this → ambiguous (≤ 1; use e.g. 0.9 for a margin against noise).
  double max_shift_cycles = 1.0;
  /// |E| (single) or sqrt(E₀² + E₉₀²) (pair) at or below this → no_signal (measurement units).
  double min_homodyne = 0;
  double sigma_homodyne = 0;    ///< σ of one homodyne measurement (units of E), for σ_v
  double sigma_heterodyne = 0;  ///< σ of one heterodyne measurement (units of H), for σ_v
  /// Tolerance for the Eq. 6 check of f_g, f_f = f_g + k/T against T [cycles].
  double orthogonality_tolerance_cycles = 1e-6;
};

template <class T>
struct VelocityEstimate {
  T velocity = 0;        ///< [m/s] radial, > 0 approaching; clamped to ±bound when ambiguous
  T doppler_shift = 0;   ///< [Hz]
  T ratio = 0;           ///< heterodyne / homodyne
  T sigma_velocity = 0;  ///< [m/s] first-order 1-σ from sigma_homodyne, sigma_heterodyne
  PixelStatus status = PixelStatus::no_signal;
};

/// Prepared velocity estimator. The constructor validates (throws std::invalid_argument);
/// every estimate*() is noexcept, allocation-free and never returns NaN/inf.
class DopplerEstimator {
 public:
  explicit DopplerEstimator(const DopplerConfig& config,
                            std::optional<DopplerCalibration> calibration = std::nullopt);

  /// From one heterodyne/homodyne pair at the same sensor phase ψ (exact expression).
  template <class T>
  VelocityEstimate<T> estimate(T heterodyne, T homodyne) const noexcept;
  /// From the ψ = 0 and ψ = 90° pairs: r = (H₀E₀ + H₉₀E₉₀)/(E₀² + E₉₀²), depth-phase free.
  template <class T>
  VelocityEstimate<T> estimate_pair(T heterodyne_0, T homodyne_0, T heterodyne_90,
                                    T homodyne_90) const noexcept;
  /// The small-shift approximation of Eq. 8, for comparison (no calibration applied).
  template <class T>
  VelocityEstimate<T> estimate_small_shift(T heterodyne, T homodyne) const noexcept;

  /// Batch over pixels (structure of arrays); all spans the same length (else nothing written
  /// and false returned). status holds PixelStatus values.
  bool estimate_batch(std::span<const float> heterodyne, std::span<const float> homodyne,
                      std::span<float> velocity, std::span<float> sigma_velocity,
                      std::span<std::uint8_t> status) const noexcept;
  bool estimate_pair_batch(std::span<const float> heterodyne_0, std::span<const float> homodyne_0,
                           std::span<const float> heterodyne_90, std::span<const float> homodyne_90,
                           std::span<float> velocity, std::span<float> sigma_velocity,
                           std::span<std::uint8_t> status) const noexcept;

  double velocity_bound_mps() const noexcept { return velocity_bound_; }
  double sensor_frequency_hz() const noexcept { return sensor_frequency_; }
  const DopplerConfig& config() const noexcept { return config_; }

 private:
  // r and its 1-σ [ratio] → estimate (inversion, bound, σ_v).
  template <class T>
  VelocityEstimate<T> from_ratio(double ratio, double sigma_ratio) const noexcept;

  DopplerConfig config_;
  std::optional<DopplerCalibration> calibration_;
  double velocity_bound_ = 0;      // [m/s] at max_shift_cycles
  double sensor_frequency_ = 0;    // f_f [Hz]
  double velocity_per_shift_ = 0;  // c / (2 f_g) [m/s per Hz]
};

}  // namespace tofpipe::core
