// The only file of tofpipe that includes OpenCV.
#include "tofpipe/outputs/colour_png.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace tofpipe::outputs {
namespace {

bool masked_in(std::span<const std::uint8_t> mask, std::size_t i) noexcept {
  return mask.empty() || mask[i] != 0;
}

}  // namespace

ColourRange percentile_range(std::span<const float> values, std::span<const std::uint8_t> mask,
                             float low_percent, float high_percent, std::vector<float>& scratch) {
  if (!mask.empty() && mask.size() != values.size()) {
    throw std::invalid_argument("percentile_range: mask has " + std::to_string(mask.size()) +
                                " entries, values " + std::to_string(values.size()));
  }
  if (!(low_percent >= 0.0F && low_percent <= high_percent && high_percent <= 100.0F)) {
    throw std::invalid_argument(
        "percentile_range: percentiles must satisfy 0 <= low <= high <= 100");
  }
  scratch.resize(values.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (masked_in(mask, i) && std::isfinite(values[i])) scratch[n++] = values[i];
  }
  if (n == 0) return {};
  // Nearest rank: the value at index round(p/100 · (n − 1)) of the sorted values.
  auto rank = [n](float percent) {
    return static_cast<std::size_t>(std::lround(percent / 100.0F * static_cast<float>(n - 1)));
  };
  const auto begin = scratch.begin();
  const auto end = scratch.begin() + static_cast<std::ptrdiff_t>(n);
  const std::size_t low_rank = rank(low_percent);
  const std::size_t high_rank = rank(high_percent);
  std::nth_element(begin, begin + static_cast<std::ptrdiff_t>(low_rank), end);
  const float low = scratch[low_rank];
  std::nth_element(begin, begin + static_cast<std::ptrdiff_t>(high_rank), end);
  float high = scratch[high_rank];
  if (!(high > low)) high = low + 1e-6F * std::max(1.0F, std::fabs(low));
  return {low, high};
}

void write_colour_png(const std::string& path, std::span<const float> values,
                      std::span<const std::uint8_t> mask, std::uint32_t width, std::uint32_t height,
                      ColourRange range) {
  const std::size_t n = static_cast<std::size_t>(width) * height;
  if (width == 0 || height == 0 || values.size() < n || (!mask.empty() && mask.size() < n)) {
    throw std::invalid_argument("write_colour_png " + path + ": image " + std::to_string(width) +
                                "x" + std::to_string(height) + " needs " + std::to_string(n) +
                                " values (got " + std::to_string(values.size()) + ")");
  }
  if (!(std::isfinite(range.min) && std::isfinite(range.max) && range.max > range.min)) {
    throw std::invalid_argument("write_colour_png " + path + ": colour range [" +
                                std::to_string(range.min) + ", " + std::to_string(range.max) +
                                "] must be finite with max > min");
  }
  const int rows = static_cast<int>(height);
  const int cols = static_cast<int>(width);
  cv::Mat levels(rows, cols, CV_8UC1);
  const float scale = 255.0F / (range.max - range.min);
  for (int v = 0; v < rows; ++v) {
    auto* row = levels.ptr<std::uint8_t>(v);
    for (int u = 0; u < cols; ++u) {
      const float value = values[static_cast<std::size_t>(v) * width + static_cast<std::size_t>(u)];
      const float level = std::isfinite(value) ? (value - range.min) * scale : 0.0F;
      row[u] = static_cast<std::uint8_t>(std::lround(std::clamp(level, 0.0F, 255.0F)));
    }
  }
  cv::Mat colour;
  cv::applyColorMap(levels, colour, cv::COLORMAP_TURBO);
  for (int v = 0; v < rows; ++v) {
    auto* row = colour.ptr<cv::Vec3b>(v);
    for (int u = 0; u < cols; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + static_cast<std::size_t>(u);
      if (!masked_in(mask, i) || !std::isfinite(values[i])) row[u] = cv::Vec3b(0, 0, 0);
    }
  }
  bool written = false;
  try {
    written = cv::imwrite(path, colour, {cv::IMWRITE_PNG_COMPRESSION, 3});
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write PNG: " + e.what());
  }
  if (!written) throw std::runtime_error(path + ": cannot write PNG (OpenCV imwrite failed)");
}

}  // namespace tofpipe::outputs
