// Live statistics of a RangeFrame stream for the monitor node (issue 5 §3): frame rate, capture →
// receipt latency p50/p99 (header stamps, CLOCK_MONOTONIC), drops from sequence gaps, the share
// of flagged pixels per core::PixelStatus, and the range error against ground truth — MAE and
// median of |range − true range| over usable pixels (outputs::range_is_usable) with a known true
// range, and the same over multipath pixels (true indirect/direct > 0.05) — for every frame whose
// ground truth arrived. Pure computation, no transport: tested without RouDi.
//
// Frame path (on_truth, on_range): noexcept, no allocation. report() closes the window.
// Medians come from a histogram of |error| in 0.1 mm bins up to 5 m (exact to ±0.05 mm; errors
// beyond 5 m fall in an overflow bin and, if the median lies there, it reads as 5 m with
// median_overflow set). MAE is exact.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/outputs/truth_ring.hpp"
#include "tofpipe/runtime/topic_statistics.hpp"

namespace tofpipe::outputs {

/// PixelStatus values 0..10 plus one bucket for anything larger (a corrupt status byte).
inline constexpr std::size_t kStatusBuckets = 12;

/// |range error| over a set of pixels.
struct ErrorSummary {
  std::uint64_t pixels = 0;
  double mae_m = 0.0;            ///< mean |error| [m]
  double median_m = 0.0;         ///< median |error| [m] (histogram bin centre, 0.1 mm bins)
  bool median_overflow = false;  ///< the median is ≥ the histogram's 5 m end
};

struct RangeMonitorReport {
  runtime::TopicStatisticsSnapshot range;  ///< rate [Hz], latency p50/p99 [µs], drops
  std::uint64_t frames = 0;                ///< range frames in the window
  std::uint64_t rejected = 0;              ///< frames with a size beyond msgs::Limits
  std::uint64_t pixels = 0;                ///< pixels of those frames
  std::array<std::uint64_t, kStatusBuckets> status_pixels{};  ///< pixels per status value
  std::uint64_t truth_received = 0;       ///< ground truths stored in the window
  std::uint64_t truth_frames = 0;         ///< range frames matched to a ground truth
  std::uint64_t truth_size_mismatch = 0;  ///< matched, but the truth's size differs
  std::uint64_t truth_ring = 0;           ///< ground truths the monitor keeps for matching
  ErrorSummary usable;                    ///< every usable pixel with a known true range
  ErrorSummary multipath;                 ///< the multipath ones among them

  /// Share of pixels with status ≠ ok, [0, 1].
  double flagged_share() const noexcept;
  /// Share of pixels whose range is a measurement (range_is_usable: ok, biased, merged_returns),
  /// [0, 1]. Not 1 − flagged: biased pixels are flagged (B was repaired) yet usable.
  double usable_share() const noexcept;
};

class RangeMonitor {
 public:
  /// Error histogram: bin width [m] and number of bins (0.1 mm × 50 000 = 5 m).
  static constexpr double kBinWidthM = 1e-4;
  static constexpr std::size_t kBins = 50'000;

  /// Allocates the truth ring and the histograms; the first window starts at now_ns [ns].
  explicit RangeMonitor(std::size_t truth_ring = 8, std::int64_t now_ns = 0,
                        float multipath_ratio = kMultipathIndirectRatio);

  /// A ground truth arrived (keep it for the range frame that will come from the same capture).
  void on_truth(const msgs::GroundTruth& truth) noexcept;
  /// A range frame arrived at receive_ns (CLOCK_MONOTONIC [ns], runtime::now_ns()).
  void on_range(const msgs::RangeFrame& frame, std::int64_t receive_ns) noexcept;
  /// The statistics since the previous report; starts a new window at now_ns.
  RangeMonitorReport report(std::int64_t now_ns) noexcept;

 private:
  struct ErrorAccumulator {
    std::vector<std::uint64_t> histogram;  // kBins + 1 (overflow)
    double sum_m = 0.0;
    std::uint64_t count = 0;
    void add(double error_m) noexcept;
    ErrorSummary summarise_and_reset() noexcept;
  };

  TruthRing truths_;
  runtime::TopicStatistics topic_;
  ErrorAccumulator usable_;
  ErrorAccumulator multipath_;
  RangeMonitorReport
      window_;  // counts of the open window (range/usable/multipath filled at report)
};

/// The monitor's one line, e.g.
/// "tof0 30.0 fps | latency p50 12.1 ms p99 18.4 ms | drops 0 | usable 96.8% | flagged 3.2%
///  (no_signal 2.9%, saturated 0.3%) | MAE 4.1 mm, median 2.8 mm (76800 px) | multipath MAE
///  9.0 mm, median 6.1 mm (2100 px) | truth 30/30"
/// or "... | no ground truth" when none arrived in the window, or "... | ground truth not matched
/// (kept: last 8)" when it arrived but no range frame found its own (latency beyond the ring).
std::string format_report(const std::string& camera, const RangeMonitorReport& report);

}  // namespace tofpipe::outputs
