#include "tofpipe/calibration/moment_demodulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tofpipe::calibration {

void DemodulatedFrame::allocate(std::uint32_t w, std::uint32_t h, std::uint32_t order) {
  width = w;
  height = h;
  m = order;
  const std::size_t n = pixel_count();
  re.assign((m + 1) * n, 0.0f);
  im.assign((m + 1) * n, 0.0f);
  ambient.assign(n, 0.0f);
  saturated.assign(n, 0);
  b0_variance.assign(n, 0.0f);
}

void MomentDemodulator::prepare(std::span<const msgs::QuadSettings> quads, std::uint32_t width,
                                std::uint32_t height, const SensorNoise& noise) {
  prepared_ = false;
  if (!(noise.conversion_gain_e_per_dn > 0.0f) || !std::isfinite(noise.conversion_gain_e_per_dn))
    throw std::invalid_argument("sensor noise: conversion_gain_e_per_dn " +
                                std::to_string(noise.conversion_gain_e_per_dn) +
                                " must be finite and > 0 [e/DN]");
  if (!(noise.read_noise_electrons >= 0.0f) || !std::isfinite(noise.read_noise_electrons))
    throw std::invalid_argument("sensor noise: read_noise_electrons " +
                                std::to_string(noise.read_noise_electrons) +
                                " must be finite and >= 0 [e]");
  if (!(noise.black_level_dn >= 0.0f) || !std::isfinite(noise.black_level_dn))
    throw std::invalid_argument("sensor noise: black_level_dn " +
                                std::to_string(noise.black_level_dn) +
                                " must be finite and >= 0 [DN]");
  plan_ = analyse_plan(quads, width, height);
  noise_ = noise;
  prepared_ = true;
}

void MomentDemodulator::prepare(const msgs::RawFrame& layout, const SensorNoise& noise) {
  if (layout.quad_count > layout.quads.size())
    throw std::invalid_argument("raw frame: quad_count " + std::to_string(layout.quad_count) +
                                " > Limits.MAX_QUADS " + std::to_string(layout.quads.size()));
  prepare(std::span(layout.quads.data(), layout.quad_count), layout.width, layout.height, noise);
}

DemodulationResult MomentDemodulator::check(const msgs::RawFrame& raw,
                                            const DemodulatedFrame& out) const noexcept {
  if (!prepared_ || raw.width != plan_.width || raw.height != plan_.height ||
      out.width != plan_.width || out.height != plan_.height || out.m != plan_.m ||
      out.re.size() != (plan_.m + 1) * plan_.pixel_count() ||
      out.b0_variance.size() != plan_.pixel_count())
    return DemodulationResult::size_mismatch;
  if (raw.quad_count > raw.quads.size() ||
      !matches_plan(plan_, std::span(raw.quads.data(), raw.quad_count)))
    return DemodulationResult::plan_mismatch;
  return DemodulationResult::ok;
}

DemodulationResult MomentDemodulator::demodulate(const msgs::RawFrame& raw,
                                                 DemodulatedFrame& out) const noexcept {
  const DemodulationResult result = check(raw, out);
  if (result == DemodulationResult::ok) demodulate_pixels(raw, out, 0, plan_.pixel_count());
  return result;
}

void MomentDemodulator::demodulate_pixels(const msgs::RawFrame& raw, DemodulatedFrame& out,
                                          std::size_t first, std::size_t last) const noexcept {
  // Planes are n pixels apart; every pointer below starts at pixel `first` and the loops run
  // over the range's `count` pixels.
  const std::size_t n = plan_.pixel_count();
  const std::size_t count = last - first;
  const std::uint16_t* images = raw.quad_images.data() + first;
  const auto image = [&](std::uint32_t q) { return images + std::size_t(q) * n; };
  const std::uint32_t saturation = raw.saturation_level;
  float* ambient = out.ambient.data() + first;
  std::uint8_t* saturated = out.saturated.data() + first;
  float* variance = out.b0_variance.data() + first;
  std::fill_n(ambient, count, 0.0f);
  std::fill_n(saturated, count, std::uint8_t{0});
  std::fill_n(variance, count, 0.0f);
  // Noise model (SensorNoise): var(q) = (q − black)/g + σ_read² [DN²]. The shot part is
  // accumulated over the buckets without clipping (q − black is an unbiased estimate of the signal
  // even where read noise makes it negative) and the sum clipped at 0; the read part is the same
  // for every pixel (added once below).
  const float black = noise_.black_level_dn;
  const float inv_gain = 1.0f / noise_.conversion_gain_e_per_dn;
  const float read_dn = noise_.read_noise_electrons * inv_gain;
  const float read_var = read_dn * read_dn;

  const auto mark_saturated = [&](std::uint32_t q) {
    const std::uint16_t* in = image(q);
    for (std::size_t p = 0; p < count; ++p) saturated[p] |= std::uint8_t(in[p] >= saturation);
  };

  // Least-squares groups: x = P·i accumulated quad by quad (vectorises over pixels).
  int ambient_terms = 0;
  for (std::uint32_t j = 0; j <= plan_.m; ++j) {
    float* re = out.re.data() + j * n + first;
    float* im = out.im.data() + j * n + first;
    std::fill_n(re, count, 0.0f);
    std::fill_n(im, count, 0.0f);
    const FrequencyGroup& g = plan_.groups[j];
    if (g.quads.empty()) continue;
    ++ambient_terms;
    float read_weight = 0;  // ½ Σ_k (wr_k² + wi_k²) [1]
    for (std::size_t k = 0; k < g.quads.size(); ++k) {
      const std::uint16_t* in = image(g.quads[k]);
      const float wa = g.ambient_weights[k], wr = g.real_weights[k], wi = g.imag_weights[k];
      if (j == 0) {
        // b_0's quads: the same pass also accumulates the shot variance of b_0 per quadrature,
        // ½ (wr² + wi²) · (q − black) / g (one more multiply-add per pixel).
        const float w2 = 0.5f * (wr * wr + wi * wi);
        const float shot_weight = w2 * inv_gain;
        read_weight += w2;
        for (std::size_t p = 0; p < count; ++p) {
          const float v = float(in[p]);
          ambient[p] += wa * v;
          re[p] += wr * v;
          im[p] += wi * v;
          variance[p] += shot_weight * (v - black);
          saturated[p] |= std::uint8_t(in[p] >= saturation);
        }
        continue;
      }
      // One pass per quad image: the weighted sums and the saturation mark.
      for (std::size_t p = 0; p < count; ++p) {
        const float v = float(in[p]);
        ambient[p] += wa * v;
        re[p] += wr * v;
        im[p] += wi * v;
        saturated[p] |= std::uint8_t(in[p] >= saturation);
      }
    }
    if (j == 0) {
      const float read_part = read_weight * read_var;
      for (std::size_t p = 0; p < count; ++p) variance[p] = std::max(variance[p], 0.0f) + read_part;
    }
  }
  if (plan_.zeroth == ZerothMoment::unmodulated) {
    // b_0 ∝ (light on) − (light off): ambient and DC cancel (seed 000 Sec. 4.3 best practice).
    const std::uint16_t* on = image(plan_.light_on_quad);
    const std::uint16_t* off = image(plan_.light_off_quad);
    float* re = out.re.data() + first;
    // b_0 is real here: its variance is var(on) + var(off).
    for (std::size_t p = 0; p < count; ++p) {
      const float v_on = float(on[p]), v_off = float(off[p]);
      re[p] = v_on - v_off;
      ambient[p] += v_off;
      variance[p] = inv_gain * std::max(v_on + v_off - 2 * black, 0.0f) + 2 * read_var;
    }
    ++ambient_terms;
    mark_saturated(plan_.light_on_quad);
    mark_saturated(plan_.light_off_quad);
  }
  const float inv_terms = 1.0f / float(std::max(ambient_terms, 1));
  for (std::size_t p = 0; p < count; ++p) ambient[p] *= inv_terms;
}

}  // namespace tofpipe::calibration
