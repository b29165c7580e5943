#include "tofpipe/outputs/output_frame.hpp"

#include <algorithm>
#include <cmath>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::outputs {
namespace {

constexpr std::size_t kMaxPixels = msgs::Limits::MAX_PIXELS;
constexpr std::size_t kMaxReturnValues = std::size_t{msgs::Limits::MAX_RETURNS} * kMaxPixels;

bool size_within_limits(std::uint32_t width, std::uint32_t height) noexcept {
  return width > 0 && height > 0 && width <= msgs::Limits::MAX_WIDTH &&
         height <= msgs::Limits::MAX_HEIGHT;
}

float finite_or_zero(float v) noexcept {
  return std::isfinite(v) ? v : 0.0F;
}

// One plane per loop so that each loop vectorises: one loop over all the planes did not
// (0.82-0.97 ms instead of 0.28-0.29 ms CPU per 320 x 240 copy_range, g++ 12 -O3).
void copy_finite(const float* in, float* out, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] = finite_or_zero(in[i]);
}

}  // namespace

OutputFrame::OutputFrame()
    : range_m(kMaxPixels),
      amplitude(kMaxPixels),
      direct(kMaxPixels),
      indirect(kMaxPixels),
      confidence(kMaxPixels),
      range_lower_m(kMaxPixels),
      range_upper_m(kMaxPixels),
      return_count(kMaxPixels),
      status(kMaxPixels),
      usable(kMaxPixels),
      returns_range_m(kMaxReturnValues),
      returns_weight(kMaxReturnValues),
      x(kMaxPixels),
      y(kMaxPixels),
      z(kMaxPixels),
      intensity(kMaxPixels),
      cloud_confidence(kMaxPixels),
      valid(kMaxPixels) {}

bool OutputFrame::copy_range(const msgs::RangeFrame& frame) noexcept {
  if (!size_within_limits(frame.width, frame.height)) return false;
  sequence = frame.header.sequence;
  stamp_capture_ns = frame.header.stamp_capture_ns;
  width = frame.width;
  height = frame.height;
  max_returns = std::min(frame.max_returns, msgs::Limits::MAX_RETURNS);
  const std::size_t n = pixels();
  for (std::size_t i = 0; i < n; ++i) {
    const float r = frame.range_m[i];
    const std::uint8_t s = frame.status[i];
    const bool finite = std::isfinite(r);
    range_m[i] = finite ? r : 0.0F;
    status[i] = static_cast<float>(s);
    usable[i] = (finite && range_is_usable(s)) ? 1 : 0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    confidence[i] = std::clamp(finite_or_zero(frame.confidence[i]), 0.0F, 1.0F);
  }
  // Not capped at max_returns: a method may find more returns than the planes hold (the planes
  // keep the first ones, docs/range.md), and how many it found is part of the measurement.
  for (std::size_t i = 0; i < n; ++i) return_count[i] = static_cast<float>(frame.return_count[i]);
  copy_finite(frame.amplitude.data(), amplitude.data(), n);
  copy_finite(frame.direct.data(), direct.data(), n);
  copy_finite(frame.indirect.data(), indirect.data(), n);
  copy_finite(frame.range_lower_m.data(), range_lower_m.data(), n);
  copy_finite(frame.range_upper_m.data(), range_upper_m.data(), n);
  // Only the planes in use: at max_returns = 1 this is one plane each, not MAX_RETURNS.
  const std::size_t return_values = std::size_t{max_returns} * n;
  copy_finite(frame.returns_range_m.data(), returns_range_m.data(), return_values);
  copy_finite(frame.returns_weight.data(), returns_weight.data(), return_values);
  has_range = true;
  has_cloud = false;
  return true;
}

bool OutputFrame::copy_cloud(const msgs::PointCloud& cloud) noexcept {
  if (!size_within_limits(cloud.width, cloud.height)) return false;
  if (has_range && (cloud.width != width || cloud.height != height)) return false;
  if (!has_range) {
    width = cloud.width;
    height = cloud.height;
    stamp_capture_ns = cloud.header.stamp_capture_ns;
  }
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  for (std::size_t i = 0; i < n; ++i) {
    const bool ok = cloud.valid[i] != 0 && std::isfinite(cloud.x[i]) && std::isfinite(cloud.y[i]) &&
                    std::isfinite(cloud.z[i]);
    x[i] = ok ? cloud.x[i] : 0.0F;
    y[i] = ok ? cloud.y[i] : 0.0F;
    z[i] = ok ? cloud.z[i] : 0.0F;
    intensity[i] = finite_or_zero(cloud.intensity[i]);
    cloud_confidence[i] = ok ? std::clamp(finite_or_zero(cloud.confidence[i]), 0.0F, 1.0F) : 0.0F;
    valid[i] = ok ? 1 : 0;
  }
  has_cloud = true;
  return true;
}

void OutputFrame::clear() noexcept {
  has_range = false;
  has_cloud = false;
  width = 0;
  height = 0;
  max_returns = 0;
  sequence = 0;
  stamp_capture_ns = 0;
}

}  // namespace tofpipe::outputs
