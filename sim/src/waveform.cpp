// Waveform Fourier coefficients, phase schemes and the effective correlation (waveform.hpp,
// sensor_model.hpp; seed 000 Sec. 4.1, Eq. 3).
#include "waveform.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tofpipe/sim/sensor_model.hpp"

namespace tofpipe::sim {
namespace detail {

namespace {
constexpr double kPi = std::numbers::pi;
}

double sinc_pi(double x) noexcept {
  if (x == 0.0) return 1.0;
  // sin(πx) = (−1)^n sin(π(x − n)) with n the nearest integer: exact zeros at integers and no
  // loss of precision for large x (beats of many cycles per exposure).
  const double n = std::nearbyint(x);
  double s = std::sin(kPi * (x - n));
  if (std::fmod(std::fabs(n), 2.0) == 1.0) s = -s;
  return s / (kPi * x);
}

std::array<double, kMaxHarmonic + 1> waveform_coefficients(const WaveformSpec& spec) noexcept {
  std::array<double, kMaxHarmonic + 1> c{};
  const std::uint32_t band = std::min(spec.harmonics, kMaxHarmonic);
  switch (spec.shape) {
    case WaveformShape::sine:
      c[0] = 0.5;
      if (band >= 1) c[1] = 0.25;
      break;
    case WaveformShape::square: {
      const double duty = spec.duty_cycle;
      c[0] = duty;
      for (std::uint32_t h = 1; h <= band; ++h) c[h] = std::sin(kPi * h * duty) / (kPi * h);
      break;
    }
    case WaveformShape::triangle:
      c[0] = 0.5;
      for (std::uint32_t h = 1; h <= band; h += 2) c[h] = 2.0 / (kPi * kPi * double(h) * h);
      break;
  }
  return c;
}

PhaseSchemeTable phase_scheme_table(PhaseScheme scheme, std::uint32_t steps) noexcept {
  PhaseSchemeTable t;
  const std::uint32_t n = std::clamp<std::uint32_t>(steps, 1, kMaxPhaseSteps);
  std::array<double, kMaxPhaseSteps> theta{};
  switch (scheme) {
    case PhaseScheme::single:
      t.count = 1;
      t.share[0] = 1.0;
      break;
    case PhaseScheme::harmonic_cancellation: {
      t.count = n;
      double total = 0;
      for (std::uint32_t k = 0; k < n; ++k) {
        theta[k] = k * kPi / (n + 1);
        t.share[k] = std::sin((k + 1) * kPi / (n + 1));
        total += t.share[k];
      }
      for (std::uint32_t k = 0; k < n; ++k) t.share[k] /= total;
      break;
    }
    case PhaseScheme::arccos:
      t.count = n;
      for (std::uint32_t k = 0; k < n; ++k) {
        theta[k] = std::acos(1.0 - (2.0 * k + 1.0) / n);
        t.share[k] = 1.0 / n;
      }
      break;
  }
  std::complex<double> fundamental = 0;
  for (std::uint32_t k = 0; k < t.count; ++k)
    fundamental += t.share[k] * std::polar(1.0, -theta[k]);
  const double centre = std::abs(fundamental) > 0 ? -std::arg(fundamental) : 0.0;
  double start = 0;
  for (std::uint32_t k = 0; k < t.count; ++k) {
    t.shift_rad[k] = theta[k] - centre;
    t.start[k] = start;
    start += t.share[k];
  }
  return t;
}

std::complex<double> scheme_factor(const PhaseSchemeTable& table, std::uint32_t harmonic) noexcept {
  std::complex<double> f = 0;
  for (std::uint32_t k = 0; k < table.count; ++k)
    f += table.share[k] * std::polar(1.0, -double(harmonic) * table.shift_rad[k]);
  return f;
}

std::complex<double> beat_scheme_factor(const PhaseSchemeTable& table, std::uint32_t harmonic,
                                        double beat_hz, double exposure_s) noexcept {
  if (beat_hz == 0.0) return scheme_factor(table, harmonic);
  const double cycles = beat_hz * exposure_s;  // ΔT
  std::complex<double> f = 0;
  for (std::uint32_t k = 0; k < table.count; ++k) {
    const double tau = table.share[k];
    const double centre_phase = kPi * cycles * (2.0 * table.start[k] + tau);
    f += tau * sinc_pi(cycles * tau) *
         std::polar(1.0, centre_phase - double(harmonic) * table.shift_rad[k]);
  }
  return f;
}

}  // namespace detail

std::array<std::complex<double>, 32> effective_correlation(const WaveformSpec& light,
                                                           const WaveformSpec& sensor,
                                                           PhaseScheme scheme,
                                                           std::uint32_t steps) noexcept {
  const auto l = detail::waveform_coefficients(light);
  const auto s = detail::waveform_coefficients(sensor);
  const auto table = detail::phase_scheme_table(scheme, steps);
  std::array<std::complex<double>, 32> c{};
  for (std::uint32_t h = 0; h < 32; ++h) c[h] = s[h] * l[h] * detail::scheme_factor(table, h);
  return c;
}

}  // namespace tofpipe::sim
