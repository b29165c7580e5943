#include "tofpipe/outputs/output_frame.hpp"

#include <algorithm>
#include <cmath>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::outputs {
namespace {

constexpr std::size_t kMaxPixels = msgs::Limits::MAX_PIXELS;

bool size_within_limits(std::uint32_t width, std::uint32_t height) noexcept {
  return width > 0 && height > 0 && width <= msgs::Limits::MAX_WIDTH &&
         height <= msgs::Limits::MAX_HEIGHT;
}

float finite_or_zero(float v) noexcept {
  return std::isfinite(v) ? v : 0.0F;
}

}  // namespace

OutputFrame::OutputFrame()
    : range_m(kMaxPixels),
      amplitude(kMaxPixels),
      confidence(kMaxPixels),
      status(kMaxPixels),
      usable(kMaxPixels),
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
  const std::size_t n = pixels();
  for (std::size_t i = 0; i < n; ++i) {
    const float r = frame.range_m[i];
    const std::uint8_t s = frame.status[i];
    const bool finite = std::isfinite(r);
    range_m[i] = finite ? r : 0.0F;
    amplitude[i] = finite_or_zero(frame.amplitude[i]);
    confidence[i] = std::clamp(finite_or_zero(frame.confidence[i]), 0.0F, 1.0F);
    status[i] = static_cast<float>(s);
    usable[i] = (finite && range_is_usable(s)) ? 1 : 0;
  }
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
  sequence = 0;
  stamp_capture_ns = 0;
}

}  // namespace tofpipe::outputs
