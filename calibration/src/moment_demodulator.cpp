#include "tofpipe/calibration/moment_demodulator.hpp"

#include <algorithm>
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
}

void MomentDemodulator::prepare(std::span<const msgs::QuadSettings> quads, std::uint32_t width,
                                std::uint32_t height) {
  prepared_ = false;
  plan_ = analyse_plan(quads, width, height);
  prepared_ = true;
}

void MomentDemodulator::prepare(const msgs::RawFrame& layout) {
  if (layout.quad_count > layout.quads.size())
    throw std::invalid_argument("raw frame: quad_count " + std::to_string(layout.quad_count) +
                                " > Limits.MAX_QUADS " + std::to_string(layout.quads.size()));
  prepare(std::span(layout.quads.data(), layout.quad_count), layout.width, layout.height);
}

DemodulationResult MomentDemodulator::demodulate(const msgs::RawFrame& raw,
                                                 DemodulatedFrame& out) const noexcept {
  if (!prepared_ || raw.width != plan_.width || raw.height != plan_.height ||
      out.width != plan_.width || out.height != plan_.height || out.m != plan_.m ||
      out.re.size() != (plan_.m + 1) * plan_.pixel_count())
    return DemodulationResult::size_mismatch;
  if (raw.quad_count > raw.quads.size() ||
      !matches_plan(plan_, std::span(raw.quads.data(), raw.quad_count)))
    return DemodulationResult::plan_mismatch;

  const std::size_t n = plan_.pixel_count();
  const std::uint16_t* images = raw.quad_images.data();
  const auto image = [&](std::uint32_t q) { return images + std::size_t(q) * n; };
  const std::uint32_t saturation = raw.saturation_level;
  float* ambient = out.ambient.data();
  std::uint8_t* saturated = out.saturated.data();
  std::fill_n(ambient, n, 0.0f);
  std::fill_n(saturated, n, std::uint8_t{0});

  const auto mark_saturated = [&](std::uint32_t q) {
    const std::uint16_t* in = image(q);
    for (std::size_t p = 0; p < n; ++p) saturated[p] |= std::uint8_t(in[p] >= saturation);
  };

  // Least-squares groups: x = P·i accumulated quad by quad (vectorises over pixels).
  int ambient_terms = 0;
  for (std::uint32_t j = 0; j <= plan_.m; ++j) {
    float* re = out.re.data() + j * n;
    float* im = out.im.data() + j * n;
    std::fill_n(re, n, 0.0f);
    std::fill_n(im, n, 0.0f);
    const FrequencyGroup& g = plan_.groups[j];
    if (g.quads.empty()) continue;
    ++ambient_terms;
    for (std::size_t k = 0; k < g.quads.size(); ++k) {
      const std::uint16_t* in = image(g.quads[k]);
      const float wa = g.ambient_weights[k], wr = g.real_weights[k], wi = g.imag_weights[k];
      // One pass per quad image: the weighted sums and the saturation mark.
      for (std::size_t p = 0; p < n; ++p) {
        const float v = float(in[p]);
        ambient[p] += wa * v;
        re[p] += wr * v;
        im[p] += wi * v;
        saturated[p] |= std::uint8_t(in[p] >= saturation);
      }
    }
  }
  if (plan_.zeroth == ZerothMoment::unmodulated) {
    // b_0 ∝ (light on) − (light off): ambient and DC cancel (seed 000 Sec. 4.3 best practice).
    const std::uint16_t* on = image(plan_.light_on_quad);
    const std::uint16_t* off = image(plan_.light_off_quad);
    float* re = out.re.data();
    for (std::size_t p = 0; p < n; ++p) {
      re[p] = float(on[p]) - float(off[p]);
      ambient[p] += float(off[p]);
    }
    ++ambient_terms;
    mark_saturated(plan_.light_on_quad);
    mark_saturated(plan_.light_off_quad);
  }
  const float inv_terms = 1.0f / float(std::max(ambient_terms, 1));
  for (std::size_t p = 0; p < n; ++p) ambient[p] *= inv_terms;
  return DemodulationResult::ok;
}

}  // namespace tofpipe::calibration
