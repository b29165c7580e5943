// Synthetic messages for the outputs tests: a RangeFrame / PointCloud / GroundTruth with known,
// per-pixel patterns. The messages are large (up to ~19 MB): always on the heap.
#pragma once

#include <cstdint>
#include <memory>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"

namespace tofpipe::outputs::testing {

/// range(u, v) = 1 + 0.01·u + 0.001·v [m], amplitude = 100 + u, confidence = 0.5, status ok;
/// like the range node at max_returns = 1 without multipath: one return (range, amplitude) in
/// plane 0, direct = amplitude, indirect 0, range interval off (lower = upper = range).
inline float pattern_range(std::uint32_t u, std::uint32_t v) {
  return 1.0F + 0.01F * u + 0.001F * v;
}

inline std::unique_ptr<msgs::RangeFrame> make_range(std::uint32_t width, std::uint32_t height,
                                                    std::uint64_t sequence,
                                                    std::uint64_t stamp_ns) {
  auto frame = std::make_unique<msgs::RangeFrame>();
  frame->header.sequence = sequence;
  frame->header.stamp_capture_ns = stamp_ns;
  frame->width = width;
  frame->height = height;
  frame->max_returns = 1;
  for (std::uint32_t v = 0; v < height; ++v) {
    for (std::uint32_t u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      frame->range_m[i] = pattern_range(u, v);
      frame->amplitude[i] = 100.0F + static_cast<float>(u);
      frame->direct[i] = frame->amplitude[i];
      frame->confidence[i] = 0.5F;
      frame->range_lower_m[i] = frame->range_m[i];
      frame->range_upper_m[i] = frame->range_m[i];
      frame->return_count[i] = 1;
      frame->returns_range_m[i] = frame->range_m[i];
      frame->returns_weight[i] = frame->amplitude[i];
      frame->status[i] = 0;
    }
  }
  return frame;
}

/// point(u, v) = (0.1·u, 0.2·v, 2 + 0.001·(u + v)) [m], intensity = u + v, confidence 0.25.
inline std::unique_ptr<msgs::PointCloud> make_cloud(std::uint32_t width, std::uint32_t height,
                                                    std::uint64_t stamp_ns) {
  auto cloud = std::make_unique<msgs::PointCloud>();
  cloud->header.stamp_capture_ns = stamp_ns;
  cloud->width = width;
  cloud->height = height;
  for (std::uint32_t v = 0; v < height; ++v) {
    for (std::uint32_t u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      cloud->x[i] = 0.1F * static_cast<float>(u);
      cloud->y[i] = 0.2F * static_cast<float>(v);
      cloud->z[i] = 2.0F + 0.001F * static_cast<float>(u + v);
      cloud->intensity[i] = static_cast<float>(u + v);
      cloud->confidence[i] = 0.25F;
      cloud->valid[i] = 1;
    }
  }
  return cloud;
}

}  // namespace tofpipe::outputs::testing
