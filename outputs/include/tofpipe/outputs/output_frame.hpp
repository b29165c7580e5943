// One range frame (and, when it came, its point cloud) copied out of shared memory for the file
// writer: the images the files are made of, sanitised so that no NaN or infinity reaches a file.
// Buffers are allocated once for the largest frame (msgs::Limits::MAX_PIXELS, MAX_RETURNS
// per-return planes: ≈ 27.6 MB per OutputFrame); the copies are noexcept and allocation-free (they
// run on the receive path) and copy only the max_returns per-return planes in use.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tofpipe/core/status.hpp"
#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"

namespace tofpipe::outputs {

/// Whether a pixel's range is a measurement (the same rule as msgs::PointCloud::valid): ok,
/// biased (B repaired, seed 000 Sec. 4.3) or merged returns. Every other status is a fallback.
constexpr bool range_is_usable(std::uint8_t status) noexcept {
  return status == static_cast<std::uint8_t>(core::PixelStatus::ok) ||
         status == static_cast<std::uint8_t>(core::PixelStatus::biased) ||
         status == static_cast<std::uint8_t>(core::PixelStatus::merged_returns);
}

struct OutputFrame {
  /// Allocates every plane for msgs::Limits::MAX_PIXELS.
  OutputFrame();

  // ---- identity of the RangeFrame ----
  std::uint64_t sequence = 0;          ///< RangeFrame header.sequence
  std::uint64_t stamp_capture_ns = 0;  ///< header.stamp_capture_ns (CLOCK_MONOTONIC) [ns]
  std::uint32_t width = 0;             ///< [px]
  std::uint32_t height = 0;            ///< [px]
  /// Planes of returns_range_m / returns_weight in use: RangeFrame.max_returns clamped to
  /// msgs::Limits::MAX_RETURNS (0 when the frame reports no per-return planes).
  std::uint32_t max_returns = 0;
  bool has_range = false;
  bool has_cloud = false;

  // ---- images, row-major, the first width·height entries in use; non-finite values → 0 ----
  std::vector<float> range_m;        ///< first-return range [m]
  std::vector<float> amplitude;      ///< first-return amplitude [a.u.]
  std::vector<float> direct;         ///< direct (first-return) component [a.u.]
  std::vector<float> indirect;       ///< indirect (global) component [a.u.]
  std::vector<float> confidence;     ///< [0, 1], clamped
  std::vector<float> range_lower_m;  ///< Karlsson-Georgiou lower bound (seed 000 Sec. 5.2) [m]
  std::vector<float> range_upper_m;  ///< Karlsson-Georgiou upper bound [m]
  /// Returns found per pixel, as float (EXR has no uint8 channel); may exceed max_returns (the
  /// return planes hold the first max_returns of them).
  std::vector<float> return_count;
  std::vector<float> status;         ///< core::PixelStatus as float (EXR has no uint8 channel)
  std::vector<std::uint8_t> usable;  ///< 1 where range_is_usable(status) and the range was finite

  // ---- per return k < max_returns, planar like the RangeFrame: [k·width·height + y·width + x]
  std::vector<float> returns_range_m;  ///< range of return k [m]
  std::vector<float> returns_weight;   ///< weight of return k [a.u.]

  // ---- organised point cloud (msgs::PointCloud), same size ----
  std::vector<float> x;  ///< right [m]
  std::vector<float> y;  ///< down [m]
  std::vector<float> z;  ///< forward [m]
  std::vector<float> intensity;
  std::vector<float> cloud_confidence;
  std::vector<std::uint8_t> valid;  ///< 1: measured point; 0: the point is (0, 0, 0), confidence 0

  std::size_t pixels() const noexcept { return static_cast<std::size_t>(width) * height; }
  /// Return k's range / weight plane (pixels() values); k < msgs::Limits::MAX_RETURNS.
  std::span<const float> return_range_plane(std::uint32_t k) const noexcept {
    return {returns_range_m.data() + k * pixels(), pixels()};
  }
  std::span<const float> return_weight_plane(std::uint32_t k) const noexcept {
    return {returns_weight.data() + k * pixels(), pixels()};
  }

  /// Copies the images of `frame` and its first max_returns per-return planes (sets has_range,
  /// clears has_cloud). False, and nothing copied, when its size is 0 or beyond msgs::Limits.
  bool copy_range(const msgs::RangeFrame& frame) noexcept;
  /// Copies `cloud` (sets has_cloud). False when its size is 0, beyond msgs::Limits, or — once a
  /// range frame is in — differs from width × height. A point with a non-finite coordinate, or
  /// valid = 0, becomes (0, 0, 0) with confidence 0 and valid 0.
  bool copy_cloud(const msgs::PointCloud& cloud) noexcept;
  /// Forgets what was copied (has_range = has_cloud = false).
  void clear() noexcept;
};

}  // namespace tofpipe::outputs
