// Dense path-length cubes from analytic transients (transient_binning.hpp).
#include "tofpipe/sim/transient_binning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "format_text.hpp"

namespace tofpipe::sim {
namespace {

bool own_light(const Scene& scene, std::uint32_t camera, std::uint32_t light) {
  return light < scene.lights.size() &&
         scene.lights[light].device == static_cast<std::int32_t>(camera);
}

double phi(double u) noexcept {
  return 0.5 * std::erfc(-u / std::sqrt(2.0));
}

/// [lo, hi) a return covers [m].
void extent(const PathReturn& r, double& lo, double& hi) noexcept {
  lo = r.path_length_m - 5.0 * r.sigma_m;
  hi = r.path_length_m + 5.0 * r.sigma_m + 12.0 * r.decay_m;
}

}  // namespace

double emg_cdf(double x, double mu, double sigma, double decay) noexcept {
  if (sigma <= 0.0 && decay <= 0.0) return x >= mu ? 1.0 : 0.0;
  if (decay <= 0.0) return phi((x - mu) / sigma);
  const double lambda = 1.0 / decay;
  if (sigma <= 0.0) return x <= mu ? 0.0 : -std::expm1(-lambda * (x - mu));
  // F = Φ(z) − exp(−λ(x−μ) + λ²σ²/2)·Φ(z − λσ), z = (x − μ)/σ; the product in logs so that a
  // large λσ does not overflow the exponential while Φ underflows.
  const double z = (x - mu) / sigma;
  const double tail = phi(z - lambda * sigma);
  if (tail <= 0.0) return phi(z);
  const double log_term =
      -lambda * (x - mu) + 0.5 * lambda * lambda * sigma * sigma + std::log(tail);
  return std::clamp(phi(z) - std::exp(log_term), 0.0, 1.0);
}

BinnedTransient bin_transient(const TransientImage& image, const Scene& scene, std::uint32_t camera,
                              double bin_width_m) {
  if (!(bin_width_m > 0.0) || !std::isfinite(bin_width_m)) {
    throw std::invalid_argument(
        detail::format_text("bin_transient: bin width {} m must be > 0", bin_width_m));
  }
  const std::size_t pixels = image.pixel_count();
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (std::size_t i = 0; i < image.returns.size(); ++i) {
    const PathReturn& r = image.returns[i];
    if (!own_light(scene, camera, r.light) || !(r.weight > 0.0F)) continue;
    double a = 0, b = 0;
    extent(r, a, b);
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
  bool has_bins = false;
  for (std::size_t c = 0; c < image.bin_lights.size(); ++c) {
    if (own_light(scene, camera, image.bin_lights[c]) && image.bin_count > 0) has_bins = true;
  }
  if (has_bins) {
    lo = std::min(lo, image.bin_start_m);
    hi = std::max(hi, image.bin_start_m + image.bin_count * image.bin_width_m);
  }
  BinnedTransient out;
  out.bin_width_m = bin_width_m;
  out.cube.width = image.width;
  out.cube.height = image.height;
  if (!(hi > lo)) {  // nothing of this camera's light: one empty bin
    out.cube.bins = 1;
    out.cube.values.assign(pixels, 0.0F);
    return out;
  }
  out.start_m = std::floor(std::max(lo, 0.0) / bin_width_m) * bin_width_m;
  const auto bins =
      static_cast<std::uint32_t>(std::max(1.0, std::ceil((hi - out.start_m) / bin_width_m)));
  out.cube.bins = bins;
  out.cube.values.assign(pixels * bins, 0.0F);
  std::vector<double> acc(bins);
  for (std::size_t p = 0; p < pixels; ++p) {
    std::fill(acc.begin(), acc.end(), 0.0);
    const std::uint32_t begin = image.return_begin.empty() ? 0 : image.return_begin[p];
    const std::uint32_t end = image.return_begin.empty() ? 0 : image.return_begin[p + 1];
    for (std::uint32_t i = begin; i < end; ++i) {
      const PathReturn& r = image.returns[i];
      if (!own_light(scene, camera, r.light) || !(r.weight > 0.0F)) continue;
      if (r.sigma_m <= 0.0F && r.decay_m <= 0.0F) {
        const double t = std::floor((r.path_length_m - out.start_m) / bin_width_m);
        if (t >= 0 && t < bins) acc[static_cast<std::size_t>(t)] += r.weight;
        continue;
      }
      double a = 0, b = 0;
      extent(r, a, b);
      const auto t0 = static_cast<std::size_t>(
          std::clamp(std::floor((a - out.start_m) / bin_width_m), 0.0, double(bins - 1)));
      const auto t1 = static_cast<std::size_t>(
          std::clamp(std::ceil((b - out.start_m) / bin_width_m), 0.0, double(bins)));
      double below = emg_cdf(out.start_m + t0 * bin_width_m, r.path_length_m, r.sigma_m, r.decay_m);
      for (std::size_t t = t0; t < t1; ++t) {
        const double above =
            emg_cdf(out.start_m + (t + 1) * bin_width_m, r.path_length_m, r.sigma_m, r.decay_m);
        acc[t] += r.weight * (above - below);
        below = above;
      }
    }
    for (std::size_t c = 0; c < image.bin_lights.size(); ++c) {
      if (!own_light(scene, camera, image.bin_lights[c])) continue;
      const float* src = image.bins.data() + (c * pixels + p) * image.bin_count;
      for (std::uint32_t b = 0; b < image.bin_count; ++b) {
        if (src[b] == 0.0F) continue;
        // Spread the source bin [s0, s1) uniformly over the cube bins it overlaps.
        const double s0 = image.bin_start_m + b * image.bin_width_m;
        const double s1 = s0 + image.bin_width_m;
        auto t = static_cast<std::size_t>(
            std::clamp(std::floor((s0 - out.start_m) / bin_width_m), 0.0, double(bins - 1)));
        for (; t < bins; ++t) {
          const double c0 = out.start_m + t * bin_width_m;
          const double c1 = c0 + bin_width_m;
          if (c0 >= s1) break;
          const double overlap = std::min(c1, s1) - std::max(c0, s0);
          if (overlap > 0) acc[t] += src[b] * overlap / image.bin_width_m;
        }
      }
    }
    float* dst = out.cube.values.data() + p * bins;
    for (std::uint32_t t = 0; t < bins; ++t) dst[t] = static_cast<float>(acc[t]);
  }
  return out;
}

}  // namespace tofpipe::sim
