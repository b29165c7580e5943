// RangeMonitor without transport: fps over the window, latency p50/p99 (nearest rank, as
// runtime::TopicStatistics defines them), drops from sequence gaps, flagged-pixel shares per
// status, and MAE / median of |range − true range| over usable pixels and over multipath pixels
// (true indirect/direct > 0.05), matched by capture stamp through the TruthRing.
#include "tofpipe/outputs/range_monitor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "test_frames.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::outputs {
namespace {

using testing::make_range;
constexpr std::int64_t kMs = 1'000'000;  // [ns]

std::unique_ptr<msgs::GroundTruth> make_truth(std::uint32_t width, std::uint32_t height,
                                              std::uint64_t stamp_ns) {
  auto truth = std::make_unique<msgs::GroundTruth>();
  truth->header.stamp_capture_ns = stamp_ns;
  truth->width = width;
  truth->height = height;
  for (std::uint32_t v = 0; v < height; ++v) {
    for (std::uint32_t u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      truth->range_m[i] = testing::pattern_range(u, v);
      truth->direct[i] = 1.0F;
      truth->indirect[i] = 0.0F;
      truth->return_count[i] = 1;
    }
  }
  return truth;
}

TEST(RangeMonitor, RateLatencyPercentilesAndDrops) {
  const std::int64_t start = 1'000 * kMs;
  RangeMonitor monitor(4, start);
  auto frame = make_range(4, 4, 0, 0);
  // 200 frames over 2 s; frame k has latency (k + 1) ms, shuffled order; sequences skip 50, 51
  // and 120 (3 drops).
  std::vector<int> latency_ms(200);
  std::iota(latency_ms.begin(), latency_ms.end(), 1);
  std::reverse(latency_ms.begin() + 50, latency_ms.end());
  std::uint64_t sequence = 0;
  for (int k = 0; k < 200; ++k) {
    if (sequence == 50) sequence = 52;
    if (sequence == 120) sequence = 121;
    const std::int64_t capture = start + k * 10 * kMs;
    frame->header.sequence = sequence++;
    frame->header.stamp_capture_ns = static_cast<std::uint64_t>(capture);
    monitor.on_range(*frame, capture + latency_ms[static_cast<std::size_t>(k)] * kMs);
  }
  const RangeMonitorReport r = monitor.report(start + 2'000 * kMs);
  EXPECT_EQ(r.frames, 200U);
  EXPECT_NEAR(r.range.rate_hz, 100.0, 1e-9);
  EXPECT_EQ(r.range.dropped_window, 3U);
  // Nearest rank: p50 = the 100th smallest of 1..200 ms, p99 = the 198th.
  EXPECT_NEAR(r.range.latency_p50_us, 100'000.0, 1.0);
  EXPECT_NEAR(r.range.latency_p99_us, 198'000.0, 1.0);
  EXPECT_EQ(r.truth_frames, 0U);  // no ground truth was given
  EXPECT_EQ(r.usable.pixels, 0U);

  // The next window starts empty.
  const RangeMonitorReport empty = monitor.report(start + 3'000 * kMs);
  EXPECT_EQ(empty.frames, 0U);
  EXPECT_EQ(empty.range.dropped_window, 0U);
  EXPECT_EQ(empty.range.dropped_total, 3U);
}

TEST(RangeMonitor, ErrorsAgainstGroundTruthWithMasks) {
  // 4 x 2 pixels, errors chosen per pixel (metres):
  //   0: ok,        +0.010, direct only                 → usable
  //   1: ok,        -0.020, indirect/direct = 0.10      → usable, multipath
  //   2: biased,    +0.030, indirect/direct = 0.04      → usable (0.04 ≤ 0.05: not multipath)
  //   3: no_signal, +5.000                              → excluded (flagged)
  //   4: ok,        +0.040, truth has no return         → excluded (no true range)
  //   5: ok,        -0.060, indirect/direct = 1.0       → usable, multipath
  //   6: saturated, +0.500                              → excluded (flagged)
  //   7: ok,        +0.002, direct = 0, indirect > 0    → usable, not multipath (no direct)
  const std::uint64_t stamp = 777 * kMs;
  RangeMonitor monitor(4, 0);
  auto truth = make_truth(4, 2, stamp);
  truth->indirect[1] = 0.10F;
  truth->indirect[2] = 0.04F;
  truth->return_count[4] = 0;
  truth->indirect[5] = 1.0F;
  truth->direct[7] = 0.0F;
  truth->indirect[7] = 0.3F;
  monitor.on_truth(*truth);

  auto frame = make_range(4, 2, 0, stamp);
  const std::array<float, 8> error = {0.010F, -0.020F, 0.030F, 5.0F, 0.040F, -0.060F, 0.5F, 0.002F};
  for (std::size_t i = 0; i < 8; ++i) frame->range_m[i] = truth->range_m[i] + error[i];
  frame->status[2] = static_cast<std::uint8_t>(core::PixelStatus::biased);
  frame->status[3] = static_cast<std::uint8_t>(core::PixelStatus::no_signal);
  frame->status[6] = static_cast<std::uint8_t>(core::PixelStatus::saturated);
  monitor.on_range(*frame, static_cast<std::int64_t>(stamp) + 5 * kMs);

  const RangeMonitorReport r = monitor.report(1'000 * kMs);
  EXPECT_EQ(r.truth_received, 1U);
  EXPECT_EQ(r.truth_frames, 1U);
  EXPECT_EQ(r.pixels, 8U);
  EXPECT_EQ(r.status_pixels[0], 5U);
  EXPECT_EQ(r.status_pixels[2], 1U);
  EXPECT_EQ(r.status_pixels[3], 1U);
  EXPECT_EQ(r.status_pixels[4], 1U);
  EXPECT_NEAR(r.flagged_share(), 3.0 / 8.0, 1e-12);
  EXPECT_NEAR(r.usable_share(), 6.0 / 8.0, 1e-12);  // ok ×5 + biased: flagged, yet usable
  // Usable: |errors| 0.010, 0.020, 0.030, 0.060, 0.002 → MAE 0.0244, median 0.020.
  ASSERT_EQ(r.usable.pixels, 5U);
  EXPECT_NEAR(r.usable.mae_m, 0.0244, 2e-6);  // float range values: ~1e-7 m rounding each
  EXPECT_NEAR(r.usable.median_m, 0.020, RangeMonitor::kBinWidthM);
  // Multipath: 0.020, 0.060 → MAE 0.040; the lower median is 0.020.
  ASSERT_EQ(r.multipath.pixels, 2U);
  EXPECT_NEAR(r.multipath.mae_m, 0.040, 2e-6);
  EXPECT_NEAR(r.multipath.median_m, 0.020, RangeMonitor::kBinWidthM);
  EXPECT_FALSE(r.usable.median_overflow);

  const std::string line = format_report("tof0", r);
  EXPECT_NE(line.find("tof0 "), std::string::npos) << line;
  EXPECT_NE(line.find("usable 75.0% | flagged 37.5%"), std::string::npos) << line;
  EXPECT_NE(line.find("no_signal 12.5%"), std::string::npos) << line;
  EXPECT_NE(line.find("saturated 12.5%"), std::string::npos) << line;
  EXPECT_NE(line.find("MAE 24.4 mm"), std::string::npos) << line;
  EXPECT_NE(line.find("multipath MAE 40.0 mm"), std::string::npos) << line;
  EXPECT_NE(line.find("truth 1/1"), std::string::npos) << line;
  EXPECT_NE(line.find("latency p50 5.0 ms"), std::string::npos) << line;
}

TEST(RangeMonitor, UnmatchedOrMismatchedTruthIsNotCompared) {
  RangeMonitor monitor(2, 0);
  auto truth = make_truth(4, 4, 100);
  monitor.on_truth(*truth);
  auto frame = make_range(4, 4, 0, 200);  // another capture
  monitor.on_range(*frame, 300);
  auto other_size = make_truth(8, 2, 400);
  monitor.on_truth(*other_size);
  frame->header.stamp_capture_ns = 400;
  frame->header.sequence = 1;
  monitor.on_range(*frame, 500);
  const RangeMonitorReport r = monitor.report(1'000 * kMs);
  EXPECT_EQ(r.frames, 2U);
  EXPECT_EQ(r.truth_frames, 0U);
  EXPECT_EQ(r.truth_size_mismatch, 1U);
  const std::string line = format_report("cam", r);
  EXPECT_NE(line.find("no ground truth (1 of another size)"), std::string::npos) << line;
}

TEST(RangeMonitor, TruthOverwrittenBeforeItsRangeFrameIsReported) {
  // A pipeline lagging by more than the ring: three truths came, the range frame is the first's.
  RangeMonitor monitor(2, 0);
  auto truth = make_truth(4, 4, 100);
  monitor.on_truth(*truth);
  truth->header.stamp_capture_ns = 200;
  monitor.on_truth(*truth);
  truth->header.stamp_capture_ns = 300;
  monitor.on_truth(*truth);
  auto frame = make_range(4, 4, 0, 100);
  monitor.on_range(*frame, 400);
  const RangeMonitorReport r = monitor.report(kMs);
  EXPECT_EQ(r.truth_received, 3U);
  EXPECT_EQ(r.truth_frames, 0U);
  const std::string line = format_report("cam", r);
  EXPECT_NE(line.find("ground truth not matched (kept: last 2)"), std::string::npos) << line;
}

TEST(RangeMonitor, HugeErrorsReadAsOverflowNotGarbage) {
  RangeMonitor monitor(2, 0);
  auto truth = make_truth(2, 2, 10);
  monitor.on_truth(*truth);
  auto frame = make_range(2, 2, 0, 10);
  for (std::size_t i = 0; i < 4; ++i) frame->range_m[i] = truth->range_m[i] + 10.0F;
  frame->range_m[3] = std::numeric_limits<float>::quiet_NaN();  // status ok, but NaN: skipped
  monitor.on_range(*frame, 20);
  const RangeMonitorReport r = monitor.report(kMs);
  ASSERT_EQ(r.usable.pixels, 3U);
  EXPECT_NEAR(r.usable.mae_m, 10.0, 1e-5);
  EXPECT_TRUE(r.usable.median_overflow);
  EXPECT_EQ(r.usable.median_m, 5.0);
  EXPECT_NE(format_report("cam", r).find("median >=5.000 m"), std::string::npos)
      << format_report("cam", r);
}

TEST(RangeMonitor, GarbageFramesAreCountedNotRead) {
  RangeMonitor monitor(2, 0);
  auto frame = make_range(4, 4, 0, 10);
  frame->width = 100000;
  monitor.on_range(*frame, 20);
  frame->width = 4;
  for (std::size_t i = 0; i < 16; ++i) frame->status[i] = 250;  // no such status
  frame->header.sequence = 1;
  monitor.on_range(*frame, 30);
  const RangeMonitorReport r = monitor.report(kMs);
  EXPECT_EQ(r.rejected, 1U);
  EXPECT_EQ(r.frames, 1U);
  EXPECT_EQ(r.status_pixels[kStatusBuckets - 1], 16U);
  const std::string line = format_report("cam", r);
  EXPECT_NE(line.find("unknown 100.0%"), std::string::npos) << line;
}

TEST(TruthRing, KeepsTheLastNAndFindsByStamp) {
  TruthRing ring(2);
  auto truth = make_truth(3, 3, 1);
  ASSERT_TRUE(ring.store(*truth));
  truth->header.stamp_capture_ns = 2;
  truth->indirect[4] = 0.06F;  // > 0.05 · direct
  ASSERT_TRUE(ring.store(*truth));
  truth->header.stamp_capture_ns = 3;
  ASSERT_TRUE(ring.store(*truth));  // evicts stamp 1
  EXPECT_EQ(ring.find(1), nullptr);
  ASSERT_NE(ring.find(2), nullptr);
  ASSERT_NE(ring.find(3), nullptr);
  EXPECT_EQ(ring.find(2)->multipath[4], 1);
  EXPECT_EQ(ring.find(2)->multipath[3], 0);
  EXPECT_EQ(ring.find(0), nullptr);
  truth->header.stamp_capture_ns = 0;
  EXPECT_FALSE(ring.store(*truth));  // no stamp: cannot be matched
  truth->header.stamp_capture_ns = 9;
  truth->width = 0;
  EXPECT_FALSE(ring.store(*truth));
  EXPECT_THROW(TruthRing(0), std::invalid_argument);
}

}  // namespace
}  // namespace tofpipe::outputs
