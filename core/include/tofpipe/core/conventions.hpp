// Conventions of the numeric core, written once (seed 000, Sec. 3.1; docs/conventions.md).
//
//   b_j = ∫_0^{2π} h(φ) e^{+i j φ} dφ      j = 0..m   (trigonometric moments)
//   b_{-j} = conj(b_j)                      (h is real)
//   B = (b_{j-k})_{j,k=0..m}                (Hermitian Toeplitz, (m+1)×(m+1))
//   φ = 2π f τ                 [rad]        (phase at the base frequency f [Hz], time of flight τ
//   [s]) d = c τ / 2 = c φ / (4π f) [m]          (range; the light travels there and back)
//
// Moments are passed as b[0..m] (m+1 complex values, b[0] real). m ranges over 1..kMaxOrder.
#pragma once

#include <complex>
#include <cstdint>
#include <numbers>

namespace tofpipe::core {

/// Largest number of non-zero harmonics m the core supports (payloads go up to m = 8).
inline constexpr int kMaxOrder = 8;
/// Largest Toeplitz size m + 1.
inline constexpr int kMaxSize = kMaxOrder + 1;

/// Speed of light in vacuum [m/s].
inline constexpr double kSpeedOfLight = 299'792'458.0;

inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

template <class T>
using Complex = std::complex<T>;

/// Phase [rad] at base frequency f [Hz] → range [m]:  d = c φ / (4π f).
constexpr double phase_to_range(double phase_rad, double base_frequency_hz) noexcept {
  return kSpeedOfLight * phase_rad / (4.0 * std::numbers::pi * base_frequency_hz);
}
/// Range [m] → phase [rad] at base frequency f [Hz].
constexpr double range_to_phase(double range_m, double base_frequency_hz) noexcept {
  return range_m * 4.0 * std::numbers::pi * base_frequency_hz / kSpeedOfLight;
}
/// Unambiguous range [m] at frequency f [Hz]: c / (2 f).
constexpr double unambiguous_range(double frequency_hz) noexcept {
  return kSpeedOfLight / (2.0 * frequency_hz);
}

}  // namespace tofpipe::core
