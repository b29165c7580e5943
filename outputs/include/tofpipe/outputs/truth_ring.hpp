// The monitor's memory of recent ground truth: the sim publishes GroundTruth when it publishes the
// RawFrame, so it reaches the monitor before the RangeFrame derived from it (which went through
// calibration and range). A ring of the last `capacity` truths, looked up by
// header.stamp_capture_ns (issue 5 header propagation). Only what the statistics need is kept:
// the true first-return range and a multipath flag per pixel. Allocated once; store() and find()
// are noexcept and allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tofpipe/msgs/ground_truth.hpp"

namespace tofpipe::outputs {

/// Multipath pixel: true indirect / direct above this (issue 5 §3 monitor brief).
inline constexpr float kMultipathIndirectRatio = 0.05F;

struct TruthFrame {
  std::uint64_t stamp_capture_ns = 0;   ///< [ns]; 0 = empty slot
  std::uint32_t width = 0;              ///< [px]
  std::uint32_t height = 0;             ///< [px]
  std::vector<float> range_m;           ///< true first-return range [m]; 0 where there is none
  std::vector<std::uint8_t> known;      ///< 1: a finite true range > 0 with at least one return
  std::vector<std::uint8_t> multipath;  ///< 1: indirect / direct > multipath_ratio (direct > 0)
};

class TruthRing {
 public:
  /// Allocates `capacity` (≥ 1) slots of msgs::Limits::MAX_PIXELS. Throws std::invalid_argument.
  explicit TruthRing(std::size_t capacity = 8, float multipath_ratio = kMultipathIndirectRatio);

  /// Copies `truth` over the oldest slot. False (nothing stored) for a size of 0 or beyond
  /// msgs::Limits, or a capture stamp of 0.
  bool store(const msgs::GroundTruth& truth) noexcept;
  /// The truth with this capture stamp, or nullptr.
  const TruthFrame* find(std::uint64_t stamp_capture_ns) const noexcept;
  std::size_t capacity() const noexcept { return slots_.size(); }
  float multipath_ratio() const noexcept { return multipath_ratio_; }

 private:
  std::vector<TruthFrame> slots_;
  std::size_t next_ = 0;
  float multipath_ratio_;
};

}  // namespace tofpipe::outputs
