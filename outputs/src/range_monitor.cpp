#include "tofpipe/outputs/range_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tofpipe/core/status.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/outputs/output_frame.hpp"

namespace tofpipe::outputs {

double RangeMonitorReport::flagged_share() const noexcept {
  if (pixels == 0) return 0.0;
  return static_cast<double>(pixels - status_pixels[0]) / static_cast<double>(pixels);
}

double RangeMonitorReport::usable_share() const noexcept {
  if (pixels == 0) return 0.0;
  std::uint64_t usable = 0;
  for (std::size_t s = 0; s < status_pixels.size(); ++s)
    if (range_is_usable(static_cast<std::uint8_t>(s))) usable += status_pixels[s];
  return static_cast<double>(usable) / static_cast<double>(pixels);
}

void RangeMonitor::ErrorAccumulator::add(double error_m) noexcept {
  sum_m += error_m;
  ++count;
  const double bin = error_m / kBinWidthM;
  const std::size_t index =
      bin < static_cast<double>(kBins) ? static_cast<std::size_t>(bin) : kBins;
  ++histogram[index];
}

ErrorSummary RangeMonitor::ErrorAccumulator::summarise_and_reset() noexcept {
  ErrorSummary s;
  s.pixels = count;
  if (count > 0) {
    s.mae_m = sum_m / static_cast<double>(count);
    // Lower median: the smallest error with at least half the pixels at or below it.
    const std::uint64_t half = (count + 1) / 2;
    std::uint64_t cumulative = 0;
    std::size_t bin = 0;
    for (; bin <= kBins; ++bin) {
      cumulative += histogram[bin];
      if (cumulative >= half) break;
    }
    s.median_overflow = bin >= kBins;
    s.median_m = s.median_overflow ? static_cast<double>(kBins) * kBinWidthM
                                   : (static_cast<double>(bin) + 0.5) * kBinWidthM;
  }
  std::fill(histogram.begin(), histogram.end(), 0);
  sum_m = 0.0;
  count = 0;
  return s;
}

RangeMonitor::RangeMonitor(std::size_t truth_ring, std::int64_t now_ns, float multipath_ratio)
    : truths_(truth_ring, multipath_ratio), topic_(now_ns) {
  usable_.histogram.assign(kBins + 1, 0);
  multipath_.histogram.assign(kBins + 1, 0);
}

void RangeMonitor::on_truth(const msgs::GroundTruth& truth) noexcept {
  if (truths_.store(truth)) ++window_.truth_received;
}

void RangeMonitor::on_range(const msgs::RangeFrame& frame, std::int64_t receive_ns) noexcept {
  topic_.on_receive(frame.header.sequence, static_cast<std::int64_t>(frame.header.stamp_capture_ns),
                    receive_ns);
  if (frame.width == 0 || frame.height == 0 || frame.width > msgs::Limits::MAX_WIDTH ||
      frame.height > msgs::Limits::MAX_HEIGHT) {
    ++window_.rejected;
    return;
  }
  ++window_.frames;
  const std::size_t n = static_cast<std::size_t>(frame.width) * frame.height;
  window_.pixels += n;
  for (std::size_t i = 0; i < n; ++i) {
    ++window_.status_pixels[std::min<std::size_t>(frame.status[i], kStatusBuckets - 1)];
  }

  const TruthFrame* truth = truths_.find(frame.header.stamp_capture_ns);
  if (truth == nullptr) return;
  if (truth->width != frame.width || truth->height != frame.height) {
    ++window_.truth_size_mismatch;
    return;
  }
  ++window_.truth_frames;
  for (std::size_t i = 0; i < n; ++i) {
    const float range = frame.range_m[i];
    if (truth->known[i] == 0 || !range_is_usable(frame.status[i]) || !std::isfinite(range)) {
      continue;
    }
    const double error = std::fabs(static_cast<double>(range) - truth->range_m[i]);
    usable_.add(error);
    if (truth->multipath[i] != 0) multipath_.add(error);
  }
}

RangeMonitorReport RangeMonitor::report(std::int64_t now_ns) noexcept {
  RangeMonitorReport out = window_;
  out.range = topic_.snapshot(now_ns);
  out.truth_ring = truths_.capacity();
  out.usable = usable_.summarise_and_reset();
  out.multipath = multipath_.summarise_and_reset();
  window_ = RangeMonitorReport{};
  return out;
}

namespace {

void append(std::string& out, const char* format, auto... values) {
  char buffer[160];
  const int n = std::snprintf(buffer, sizeof(buffer), format, values...);
  if (n > 0)
    out.append(buffer, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof(buffer) - 1));
}

/// "4.1 mm" below 1 m, else "1.234 m".
void append_length(std::string& out, double metres, bool at_least = false) {
  if (at_least) out += ">=";
  if (metres < 1.0) {
    append(out, "%.1f mm", metres * 1e3);
  } else {
    append(out, "%.3f m", metres);
  }
}

void append_errors(std::string& out, const char* label, const ErrorSummary& e) {
  out += label;
  if (e.pixels == 0) {
    out += " - (0 px)";
    return;
  }
  out += " MAE ";
  append_length(out, e.mae_m);
  out += ", median ";
  append_length(out, e.median_m, e.median_overflow);
  append(out, " (%llu px)", static_cast<unsigned long long>(e.pixels));
}

}  // namespace

std::string format_report(const std::string& camera, const RangeMonitorReport& r) {
  std::string out = camera;
  append(out, " %.1f fps", r.range.rate_hz);
  if (r.range.latency_samples > 0) {
    append(out, " | latency p50 %.1f ms p99 %.1f ms", r.range.latency_p50_us * 1e-3,
           r.range.latency_p99_us * 1e-3);
  } else {
    out += " | latency -";
  }
  append(out, " | drops %llu", static_cast<unsigned long long>(r.range.dropped_window));
  if (r.range.dropped_total != r.range.dropped_window) {
    append(out, " (%llu total)", static_cast<unsigned long long>(r.range.dropped_total));
  }
  if (r.rejected > 0) append(out, " | rejected %llu", static_cast<unsigned long long>(r.rejected));
  if (r.pixels == 0) {
    out += " | no range frames";
    return out;
  }
  append(out, " | usable %.1f%%", 100.0 * r.usable_share());
  append(out, " | flagged %.1f%%", 100.0 * r.flagged_share());
  // The flagged statuses, largest first, at most four.
  std::array<std::size_t, kStatusBuckets> order{};
  for (std::size_t i = 0; i < kStatusBuckets; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return r.status_pixels[a] > r.status_pixels[b];
  });
  std::string detail;
  int listed = 0;
  for (const std::size_t s : order) {
    if (s == 0 || r.status_pixels[s] == 0 || listed == 4) continue;
    const double share =
        100.0 * static_cast<double>(r.status_pixels[s]) / static_cast<double>(r.pixels);
    if (!detail.empty()) detail += ", ";
    detail += s + 1 < kStatusBuckets
                  ? std::string(core::to_string(static_cast<core::PixelStatus>(s)))
                  : std::string("unknown");
    append(detail, " %.1f%%", share);
    ++listed;
  }
  if (!detail.empty()) out += " (" + detail + ")";
  if (r.truth_frames == 0 && r.truth_received > 0 && r.truth_size_mismatch == 0) {
    // Truth came but was overwritten before its range frame: the pipeline lags by more than
    // the ring (or the stamps are not propagated).
    append(out, " | ground truth not matched (kept: last %llu)",
           static_cast<unsigned long long>(r.truth_ring));
    return out;
  }
  if (r.truth_frames == 0) {
    out += " | no ground truth";
    if (r.truth_size_mismatch > 0) {
      append(out, " (%llu of another size)",
             static_cast<unsigned long long>(r.truth_size_mismatch));
    }
    return out;
  }
  append_errors(out, " |", r.usable);
  append_errors(out, " | multipath", r.multipath);
  append(out, " | truth %llu/%llu", static_cast<unsigned long long>(r.truth_frames),
         static_cast<unsigned long long>(r.frames));
  return out;
}

}  // namespace tofpipe::outputs
