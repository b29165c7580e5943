#include "tofpipe/calibration/gaussian_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tofpipe::calibration {

void GaussianSmoother::prepare(std::uint32_t width, std::uint32_t height, float sigma_px,
                               std::uint32_t slots, std::uint32_t bands) {
  if (!(sigma_px > 0.0f && sigma_px <= 16.0f))
    throw std::invalid_argument("smoothing: sigma_px " + std::to_string(sigma_px) +
                                " must be in (0, 16] (0 disables smoothing before prepare)");
  if (width == 0 || height == 0)
    throw std::invalid_argument("smoothing: image size " + std::to_string(width) + "×" +
                                std::to_string(height) + " is empty");
  if (slots == 0 || bands == 0)
    throw std::invalid_argument("smoothing: slots " + std::to_string(slots) + " and bands " +
                                std::to_string(bands) + " must be >= 1");
  width_ = width;
  height_ = height;
  slots_ = slots;
  bands_ = bands;
  radius_ = int(std::ceil(3.0f * sigma_px));
  kernel_.assign(2 * radius_ + 1, 0.0f);
  double sum = 0;
  std::vector<double> g(kernel_.size());
  for (int k = -radius_; k <= radius_; ++k) {
    g[k + radius_] = std::exp(-double(k) * k / (2.0 * double(sigma_px) * sigma_px));
    sum += g[k + radius_];
  }
  for (std::size_t i = 0; i < g.size(); ++i) kernel_[i] = float(g[i] / sum);
  const std::size_t n = std::size_t(width) * height;
  weight_.assign(n, 1.0f);
  normaliser_.assign(n, 1.0f);
  mask_pass_.assign(n, 0.0f);
  row_pass_.assign(slots * n, 0.0f);
  scratch_.assign(std::size_t(bands) * width, 0.0f);
}

void GaussianSmoother::horizontal(const float* in, float* out) const noexcept {
  const int w = int(width_), r = radius_;
  const float* g = kernel_.data() + r;  // g[k], k = −r..r
  // The border columns with the clipped kernel, the interior k-outer so the x loop vectorises;
  // both add the terms in ascending k (the same sums: bit for bit at σ = 0.6 px on 320×240; with
  // wider kernels GCC's FMA contraction of the two loops may differ by 1 ulp).
  const int interior_begin = std::min(r, w), interior_end = std::max(interior_begin, w - r);
  const auto border = [&](int x) noexcept {
    const int lo = std::max(-r, -x), hi = std::min(r, w - 1 - x);
    float s = 0;
    for (int k = lo; k <= hi; ++k) s += g[k] * in[x + k];
    out[x] = s;
  };
  for (int x = 0; x < interior_begin; ++x) border(x);
  for (int x = interior_end; x < w; ++x) border(x);
  std::fill(out + interior_begin, out + interior_end, 0.0f);
  for (int k = -r; k <= r; ++k) {
    const float gk = g[k];
    const float* shifted = in + k;
    for (int x = interior_begin; x < interior_end; ++x) out[x] += gk * shifted[x];
  }
}

void GaussianSmoother::vertical(const float* pass, int y, float* out) const noexcept {
  const int w = int(width_), h = int(height_), r = radius_;
  const float* g = kernel_.data() + r;
  const int lo = std::max(-r, -y), hi = std::min(r, h - 1 - y);
  std::fill_n(out, w, 0.0f);
  for (int k = lo; k <= hi; ++k) {
    const float gk = g[k];
    const float* in = pass + std::size_t(y + k) * w;
    for (int x = 0; x < w; ++x) out[x] += gk * in[x];
  }
}

void GaussianSmoother::mask_rows(const std::uint8_t* valid, std::uint32_t y0,
                                 std::uint32_t y1) noexcept {
  const std::size_t w = width_;
  for (std::size_t p = y0 * w; p < y1 * w; ++p) weight_[p] = valid[p] ? 1.0f : 0.0f;
  for (std::size_t y = y0; y < y1; ++y)
    horizontal(weight_.data() + y * w, mask_pass_.data() + y * w);
}

void GaussianSmoother::plane_rows(std::uint32_t slot, const float* plane, std::uint32_t y0,
                                  std::uint32_t y1, std::uint32_t band) noexcept {
  const std::size_t w = width_;
  float* weighted = scratch_.data() + band * w;
  float* pass = row_pass_.data() + slot * (w * height_);
  for (std::size_t y = y0; y < y1; ++y) {
    const float* v = plane + y * w;
    const float* weight = weight_.data() + y * w;
    // Invalid pixels may hold anything (even NaN): they contribute an exact 0.
    for (std::size_t x = 0; x < w; ++x) weighted[x] = weight[x] > 0 ? v[x] : 0.0f;
    horizontal(weighted, pass + y * w);
  }
}

void GaussianSmoother::normaliser_rows(std::uint32_t y0, std::uint32_t y1) noexcept {
  for (std::uint32_t y = y0; y < y1; ++y)
    vertical(mask_pass_.data(), int(y), normaliser_.data() + std::size_t(y) * width_);
}

void GaussianSmoother::finish_rows(std::uint32_t slot, float* plane, std::uint32_t y0,
                                   std::uint32_t y1, std::uint32_t band) noexcept {
  const std::size_t w = width_;
  float* out = scratch_.data() + band * w;
  const float* pass = row_pass_.data() + slot * (w * height_);
  for (std::size_t y = y0; y < y1; ++y) {
    // The row goes to the band's one-row scratch and straight into the normalisation; invalid
    // pixels (and those without a valid neighbour) keep their own value.
    vertical(pass, int(y), out);
    const float* weight = weight_.data() + y * w;
    const float* normaliser = normaliser_.data() + y * w;
    float* row = plane + y * w;
    for (std::size_t x = 0; x < w; ++x)
      if (weight[x] > 0 && normaliser[x] > 0) row[x] = out[x] / normaliser[x];
  }
}

bool GaussianSmoother::set_mask(std::span<const std::uint8_t> valid) noexcept {
  if (valid.size() != weight_.size() || weight_.empty()) return false;
  mask_rows(valid.data(), 0, height_);
  normaliser_rows(0, height_);
  return true;
}

bool GaussianSmoother::smooth(std::span<float> plane) noexcept {
  if (plane.size() != weight_.size() || weight_.empty()) return false;
  plane_rows(0, plane.data(), 0, height_, 0);
  finish_rows(0, plane.data(), 0, height_, 0);
  return true;
}

}  // namespace tofpipe::calibration
