// Per-topic receive statistics: rate, latency from the capture stamp to receipt, and drops
// counted from gaps in the publisher's sequence numbers. Updated on the frame path: noexcept,
// no allocation (fixed latency window). A snapshot closes the current window (the node does it
// once per status period) and reports p50/p99 over it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace tofpipe::runtime {

struct TopicStatisticsSnapshot {
  std::uint64_t received_total = 0;   ///< samples seen since start
  std::uint64_t dropped_total = 0;    ///< sequence numbers skipped since start
  std::uint64_t sequence_resets = 0;  ///< times the sequence went backwards (publisher restart)
  std::uint64_t last_sequence = 0;
  std::uint64_t received_window = 0;  ///< samples in this window
  std::uint64_t dropped_window = 0;
  double window_s = 0.0;              ///< window length [s]
  double rate_hz = 0.0;               ///< received_window / window_s [Hz]
  double latency_p50_us = 0.0;        ///< capture stamp → receipt, median over the window [µs]
  double latency_p99_us = 0.0;        ///< 99th percentile [µs]
  double latency_max_us = 0.0;        ///< maximum [µs]
  std::uint64_t latency_samples = 0;  ///< latencies behind the percentiles (≤ kLatencyWindow)
};

class TopicStatistics {
 public:
  /// Latencies kept per window for the percentiles; beyond it the newest overwrite the oldest.
  static constexpr std::size_t kLatencyWindow = 4096;

  /// Starts the first window at `now_ns` (CLOCK_MONOTONIC [ns], see clock.hpp).
  explicit TopicStatistics(std::int64_t now_ns = 0) noexcept : window_start_ns_(now_ns) {}

  /// One received sample. The first sample only sets the reference (a subscriber that joins
  /// mid-stream has dropped nothing). sequence ≤ previous counts as a publisher restart, not as
  /// drops. A capture stamp of 0 means "none" and adds no latency.
  void on_receive(std::uint64_t sequence, std::int64_t capture_stamp_ns,
                  std::int64_t receive_stamp_ns) noexcept;

  /// Statistics of the window since the previous snapshot; starts a new window at `now_ns`.
  TopicStatisticsSnapshot snapshot(std::int64_t now_ns) noexcept;

 private:
  std::array<float, kLatencyWindow> latencies_us_{};
  std::array<float, kLatencyWindow> scratch_{};
  std::size_t latency_count_ = 0;  // valid entries (≤ kLatencyWindow)
  std::size_t latency_next_ = 0;   // ring position
  float latency_max_us_ = 0.0F;
  std::int64_t window_start_ns_ = 0;
  std::uint64_t received_total_ = 0;
  std::uint64_t dropped_total_ = 0;
  std::uint64_t resets_ = 0;
  std::uint64_t last_sequence_ = 0;
  std::uint64_t received_window_ = 0;
  std::uint64_t dropped_window_ = 0;
  bool have_sequence_ = false;
};

}  // namespace tofpipe::runtime
