#include "tofpipe/runtime/topic_statistics.hpp"

#include <gtest/gtest.h>

namespace tofpipe::runtime {
namespace {

constexpr std::int64_t kMs = 1'000'000;  // [ns]

TEST(TopicStatistics, CountsDropsFromSequenceGapsExactly) {
  TopicStatistics s(0);
  // Sequences 5,6,7 then 10 (8, 9 lost) then 11, then 20 (12..19 lost): 10 drops.
  for (std::uint64_t seq : {5, 6, 7, 10, 11, 20}) s.on_receive(seq, 0, 1);
  const auto snap = s.snapshot(1000 * kMs);
  EXPECT_EQ(snap.received_total, 6u);
  EXPECT_EQ(snap.dropped_total, 10u);
  EXPECT_EQ(snap.dropped_window, 10u);
  EXPECT_EQ(snap.sequence_resets, 0u);
  EXPECT_EQ(snap.last_sequence, 20u);
}

TEST(TopicStatistics, FirstSampleIsNotADropAndRestartIsAReset) {
  TopicStatistics s(0);
  s.on_receive(1000, 0, 1);  // joined mid-stream
  s.on_receive(1001, 0, 2);
  s.on_receive(0, 0, 3);  // publisher restarted
  s.on_receive(1, 0, 4);
  const auto snap = s.snapshot(10);
  EXPECT_EQ(snap.dropped_total, 0u);
  EXPECT_EQ(snap.sequence_resets, 1u);
}

TEST(TopicStatistics, RateIsSamplesPerWindow) {
  TopicStatistics s(0);
  for (int i = 0; i < 30; ++i) s.on_receive(i, 0, i * 33 * kMs);
  const auto snap = s.snapshot(1000 * kMs);
  EXPECT_DOUBLE_EQ(snap.window_s, 1.0);
  EXPECT_DOUBLE_EQ(snap.rate_hz, 30.0);
  // The next window starts empty but keeps the totals.
  const auto next = s.snapshot(1500 * kMs);
  EXPECT_EQ(next.received_window, 0u);
  EXPECT_EQ(next.received_total, 30u);
  EXPECT_DOUBLE_EQ(next.rate_hz, 0.0);
}

TEST(TopicStatistics, LatencyPercentilesNearestRank) {
  TopicStatistics s(0);
  // Latencies 1..100 µs: nearest-rank p50 = 50 µs, p99 = 99 µs, max 100 µs.
  for (int i = 1; i <= 100; ++i) {
    const std::int64_t capture = 5'000'000'000LL;
    s.on_receive(i, capture, capture + i * 1000);
  }
  const auto snap = s.snapshot(6'000'000'000LL);
  EXPECT_EQ(snap.latency_samples, 100u);
  EXPECT_DOUBLE_EQ(snap.latency_p50_us, 50.0);
  EXPECT_DOUBLE_EQ(snap.latency_p99_us, 99.0);
  EXPECT_DOUBLE_EQ(snap.latency_max_us, 100.0);
}

TEST(TopicStatistics, NoStampNoLatencyAndFutureStampsClampToZero) {
  TopicStatistics s(0);
  s.on_receive(1, 0, 100);  // no capture stamp
  EXPECT_EQ(s.snapshot(1000).latency_samples, 0u);
  s.on_receive(2, 2000, 1000);  // stamp after receipt (clock skew)
  const auto snap = s.snapshot(3000);
  EXPECT_EQ(snap.latency_samples, 1u);
  EXPECT_DOUBLE_EQ(snap.latency_p99_us, 0.0);
}

TEST(TopicStatistics, WindowKeepsTheNewestLatencies) {
  TopicStatistics s(0);
  const std::size_t n = TopicStatistics::kLatencyWindow;
  // First n samples at 1000 µs, next n at 10 µs: only the newest n count.
  for (std::size_t i = 0; i < 2 * n; ++i) {
    const std::int64_t latency_ns = i < n ? 1'000'000 : 10'000;
    s.on_receive(i, 1'000'000'000, 1'000'000'000 + latency_ns);
  }
  const auto snap = s.snapshot(2'000'000'000);
  EXPECT_EQ(snap.latency_samples, n);
  EXPECT_DOUBLE_EQ(snap.latency_p99_us, 10.0);
}

}  // namespace
}  // namespace tofpipe::runtime
