#include "tofpipe/calibration/gaussian_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tofpipe::calibration {

void GaussianSmoother::prepare(std::uint32_t width, std::uint32_t height, float sigma_px) {
  if (!(sigma_px > 0.0f && sigma_px <= 16.0f))
    throw std::invalid_argument("smoothing: sigma_px " + std::to_string(sigma_px) +
                                " must be in (0, 16] (0 disables smoothing before prepare)");
  if (width == 0 || height == 0)
    throw std::invalid_argument("smoothing: image size " + std::to_string(width) + "×" +
                                std::to_string(height) + " is empty");
  width_ = width;
  height_ = height;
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
  weighted_.assign(n, 0.0f);
  row_pass_.assign(n, 0.0f);
  result_.assign(width, 0.0f);
}

void GaussianSmoother::convolve(const float* src, float* dst, float* finish) noexcept {
  const int w = int(width_), h = int(height_), r = radius_;
  const float* g = kernel_.data() + r;  // g[k], k = −r..r
  float* tmp = row_pass_.data();
  // Horizontal: the border columns with the clipped kernel, the interior k-outer so the x loop
  // vectorises; both add the terms in ascending k (the same sums: bit for bit at σ = 0.6 px on
  // 320×240; with wider kernels GCC's FMA contraction of the two loops may differ by 1 ulp).
  const int interior_begin = std::min(r, w), interior_end = std::max(interior_begin, w - r);
  const auto border = [&](const float* in, float* out, int x) noexcept {
    const int lo = std::max(-r, -x), hi = std::min(r, w - 1 - x);
    float s = 0;
    for (int k = lo; k <= hi; ++k) s += g[k] * in[x + k];
    out[x] = s;
  };
  for (int y = 0; y < h; ++y) {
    const float* in = src + std::size_t(y) * w;
    float* out = tmp + std::size_t(y) * w;
    for (int x = 0; x < interior_begin; ++x) border(in, out, x);
    for (int x = interior_end; x < w; ++x) border(in, out, x);
    std::fill(out + interior_begin, out + interior_end, 0.0f);
    for (int k = -r; k <= r; ++k) {
      const float gk = g[k];
      const float* shifted = in + k;
      for (int x = interior_begin; x < interior_end; ++x) out[x] += gk * shifted[x];
    }
  }
  for (int y = 0; y < h; ++y) {
    const int lo = std::max(-r, -y), hi = std::min(r, h - 1 - y);
    // With `finish`, the row goes to a one-row scratch and straight into the normalisation.
    float* out = finish ? dst : dst + std::size_t(y) * w;
    std::fill_n(out, w, 0.0f);
    for (int k = lo; k <= hi; ++k) {
      const float gk = g[k];
      const float* in = tmp + std::size_t(y + k) * w;
      for (int x = 0; x < w; ++x) out[x] += gk * in[x];
    }
    if (finish) {
      const std::size_t row = std::size_t(y) * w;
      const float* weight = weight_.data() + row;
      const float* normaliser = normaliser_.data() + row;
      float* plane = finish + row;
      for (int x = 0; x < w; ++x)
        if (weight[x] > 0 && normaliser[x] > 0) plane[x] = out[x] / normaliser[x];
    }
  }
}

bool GaussianSmoother::set_mask(std::span<const std::uint8_t> valid) noexcept {
  if (valid.size() != weight_.size() || weight_.empty()) return false;
  for (std::size_t p = 0; p < valid.size(); ++p) weight_[p] = valid[p] ? 1.0f : 0.0f;
  convolve(weight_.data(), normaliser_.data(), nullptr);
  return true;
}

bool GaussianSmoother::smooth(std::span<float> plane) noexcept {
  if (plane.size() != weight_.size() || weight_.empty()) return false;
  const std::size_t n = plane.size();
  // Invalid pixels may hold anything (even NaN): they contribute an exact 0.
  for (std::size_t p = 0; p < n; ++p) weighted_[p] = weight_[p] > 0 ? plane[p] : 0.0f;
  // The vertical pass of row y reads only the row pass, so the result is written into the
  // plane row by row (no full-size result buffer).
  convolve(weighted_.data(), result_.data(), plane.data());
  return true;
}

}  // namespace tofpipe::calibration
