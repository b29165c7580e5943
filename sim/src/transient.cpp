// Characteristic functions of analytic and binned transients (transient.hpp file comment).
#include "tofpipe/sim/transient.hpp"

#include <cmath>
#include <numbers>

#include "tofpipe/core/conventions.hpp"

namespace tofpipe::sim {

void TransientImage::resize(std::uint32_t w, std::uint32_t h) {
  width = w;
  height = h;
  const std::size_t n = pixel_count();
  returns.clear();
  return_begin.assign(n + 1, 0);
  bin_count = 0;
  bin_lights.clear();
  bins.clear();
  first_range_m.assign(n, 0.0f);
  radial_velocity_mps.assign(n, 0.0f);
  direct.assign(n, 0.0f);
  indirect.assign(n, 0.0f);
}

std::complex<double> characteristic(const PathReturn& r, double frequency_hz) noexcept {
  // κ = 2πν/c [rad/m]: phase per metre of optical path at frequency ν.
  const double kappa = 2.0 * std::numbers::pi * frequency_hz / core::kSpeedOfLight;
  const double phase = kappa * double(r.path_length_m);
  std::complex<double> value = std::polar(double(r.weight), phase);
  if (r.kind == ReturnKind::emg) {
    const double s = kappa * double(r.sigma_m);
    // Exponential of mean `decay`: E[e^{iκX}] = 1 / (1 − iκ·decay).
    value *= std::exp(-0.5 * s * s) / std::complex<double>(1.0, -kappa * double(r.decay_m));
  }
  return value;
}

std::complex<double> characteristic(const TransientImage& image, std::size_t pixel,
                                    std::uint32_t light, double frequency_hz) noexcept {
  std::complex<double> sum = 0;
  if (pixel >= image.pixel_count() || image.return_begin.size() != image.pixel_count() + 1)
    return sum;
  for (std::uint32_t k = image.return_begin[pixel]; k < image.return_begin[pixel + 1]; ++k)
    if (image.returns[k].light == light) sum += characteristic(image.returns[k], frequency_hz);
  return sum + binned_characteristic(image, pixel, light, frequency_hz);
}

std::complex<double> binned_characteristic(const TransientImage& image, std::size_t pixel,
                                           std::uint32_t light, double frequency_hz) noexcept {
  std::complex<double> sum = 0;
  if (pixel >= image.pixel_count()) return sum;
  if (image.bin_count == 0) return sum;
  const double kappa = 2.0 * std::numbers::pi * frequency_hz / core::kSpeedOfLight;
  const double half = 0.5 * kappa * image.bin_width_m;
  // A box of width ΔL: sinc(κΔL/2) times the phase at its centre.
  const double box = half == 0.0 ? 1.0 : std::sin(half) / half;
  const std::complex<double> step = std::polar(1.0, kappa * image.bin_width_m);
  const std::size_t pixels = image.pixel_count();
  for (std::size_t c = 0; c < image.bin_lights.size(); ++c) {
    if (image.bin_lights[c] != light) continue;
    const float* bins = image.bins.data() + (c * pixels + pixel) * image.bin_count;
    std::complex<double> rotor =
        std::polar(1.0, kappa * (image.bin_start_m + 0.5 * image.bin_width_m));
    std::complex<double> acc = 0;
    for (std::uint32_t b = 0; b < image.bin_count; ++b) {
      acc += double(bins[b]) * rotor;
      rotor *= step;
    }
    sum += box * acc;
  }
  return sum;
}

}  // namespace tofpipe::sim
