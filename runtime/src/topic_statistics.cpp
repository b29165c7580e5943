#include "tofpipe/runtime/topic_statistics.hpp"

#include <algorithm>
#include <cmath>

namespace tofpipe::runtime {
namespace {

// Nearest-rank percentile of values[0..n) (reorders them). p in (0, 100].
double percentile(float* values, std::size_t n, double p) noexcept {
  if (n == 0) return 0.0;
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(n)));
  rank = std::clamp<std::size_t>(rank, 1, n);
  std::nth_element(values, values + (rank - 1), values + n);
  return values[rank - 1];
}

}  // namespace

void TopicStatistics::on_receive(std::uint64_t sequence, std::int64_t capture_stamp_ns,
                                 std::int64_t receive_stamp_ns) noexcept {
  ++received_total_;
  ++received_window_;
  if (have_sequence_) {
    if (sequence > last_sequence_) {
      const std::uint64_t gap = sequence - last_sequence_ - 1;
      dropped_total_ += gap;
      dropped_window_ += gap;
    } else {
      ++resets_;  // the publisher restarted (or a second publisher shares the topic)
    }
  }
  have_sequence_ = true;
  last_sequence_ = sequence;

  if (capture_stamp_ns > 0) {
    // A stamp from the future (clock skew across hosts) clamps to 0, never goes negative.
    const double latency_us =
        std::max<double>(0.0, static_cast<double>(receive_stamp_ns - capture_stamp_ns) * 1e-3);
    const auto value = static_cast<float>(latency_us);
    latencies_us_[latency_next_] = value;
    latency_next_ = (latency_next_ + 1) % kLatencyWindow;
    latency_count_ = std::min(latency_count_ + 1, kLatencyWindow);
    latency_max_us_ = std::max(latency_max_us_, value);
  }
}

TopicStatisticsSnapshot TopicStatistics::snapshot(std::int64_t now_ns) noexcept {
  TopicStatisticsSnapshot s;
  s.received_total = received_total_;
  s.dropped_total = dropped_total_;
  s.sequence_resets = resets_;
  s.last_sequence = last_sequence_;
  s.received_window = received_window_;
  s.dropped_window = dropped_window_;
  s.window_s = std::max(0.0, static_cast<double>(now_ns - window_start_ns_) * 1e-9);
  s.rate_hz = s.window_s > 0.0 ? static_cast<double>(received_window_) / s.window_s : 0.0;
  s.latency_samples = latency_count_;
  if (latency_count_ > 0) {
    std::copy_n(latencies_us_.begin(), latency_count_, scratch_.begin());
    s.latency_p50_us = percentile(scratch_.data(), latency_count_, 50.0);
    s.latency_p99_us = percentile(scratch_.data(), latency_count_, 99.0);
    s.latency_max_us = latency_max_us_;
  }
  window_start_ns_ = now_ns;
  received_window_ = 0;
  dropped_window_ = 0;
  latency_count_ = 0;
  latency_next_ = 0;
  latency_max_us_ = 0.0F;
  return s;
}

}  // namespace tofpipe::runtime
