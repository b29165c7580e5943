// monitor: prints one line of live statistics about /tofpipe/<camera>/range every interval_s —
// frame rate, capture → receipt latency p50/p99, drops, the share of flagged pixels per status,
// and the range error against /tofpipe/<camera>/ground_truth (MAE and median, on usable pixels
// and on multipath pixels) whenever the sim publishes it (tofpipe::outputs::RangeMonitor,
// docs/outputs.md). Publishes nothing but its NodeStatus. Its lines go to stderr like every
// node's log, so `tofpipe launch` shows them prefixed [monitor] in the launch terminal.
#include <cctype>
#include <chrono>
#include <cstdint>
#include <string>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/outputs/range_monitor.hpp"
#include "tofpipe/runtime/clock.hpp"
#include "tofpipe/runtime/node.hpp"

namespace {

using tofpipe::runtime::ConfigError;
using tofpipe::runtime::Node;

int run(Node& node) {
  // ---- setup: parameters ----
  const std::string camera = node.declare_string(
      "camera", "camera0", "camera name: topics /tofpipe/<camera>/range and /ground_truth");
  const double interval_s =
      node.declare<double>("interval_s", 1.0, "s", 0.1, 3600.0, "one statistics line per interval");
  const auto truth_ring = node.declare<std::uint64_t>(
      "truth_ring", 64, "frames", 1, 256,
      "recent ground truths kept to match range frames by capture stamp (~1.8 MB each; 64 covers "
      "2.1 s of pipeline latency at 30 fps)");
  const double multipath_ratio = node.declare<double>(
      "multipath_ratio", 0.05, "", 0.0, 1e6, "multipath pixel: true indirect / direct above this");
  if (camera.empty()) throw ConfigError("monitor: parameter camera: empty");
  for (const char c : camera) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
      throw ConfigError("monitor: parameter camera: '" + camera +
                        "' cannot be a topic segment (use [A-Za-z0-9_])");
    }
  }
  tofpipe::outputs::RangeMonitor monitor(truth_ring, tofpipe::runtime::now_ns(),
                                         static_cast<float>(multipath_ratio));

  // ---- setup: topics ----
  const std::string prefix = "/tofpipe/" + camera;
  auto range_in =
      node.subscribe<tofpipe::msgs::RangeFrame>(prefix + "/range", {.queue_capacity = 2});
  auto truth_in =
      node.subscribe<tofpipe::msgs::GroundTruth>(prefix + "/ground_truth", {.queue_capacity = 2});
  node.log().info("statistics of {} against {} every {} s", range_in.topic(), truth_in.topic(),
                  interval_s);

  // ---- run ----
  // Ground truth is taken before range frames: the sim publishes it with the raw frame, so it is
  // queued before the range frame made from that raw frame.
  const auto interval_ns = static_cast<std::int64_t>(interval_s * 1e9);
  std::int64_t next_report_ns = tofpipe::runtime::now_ns() + interval_ns;
  auto drain_truth = [&] {
    while (true) {
      auto truth = truth_in.take();
      if (!truth) break;
      monitor.on_truth(truth.value().get());
    }
  };
  node.set_running();
  while (!tofpipe::runtime::shutdown_requested()) {
    node.housekeeping();
    drain_truth();
    if (range_in.wait(std::chrono::milliseconds(20))) {
      drain_truth();
      while (true) {
        auto range = range_in.take();
        if (!range) break;
        monitor.on_range(range.value().get(), tofpipe::runtime::now_ns());
      }
    }
    const std::int64_t now = tofpipe::runtime::now_ns();
    if (now >= next_report_ns) {
      node.log().info("{}", tofpipe::outputs::format_report(camera, monitor.report(now)));
      next_report_ns += interval_ns;
      if (next_report_ns <= now) next_report_ns = now + interval_ns;  // after a stall: no burst
    }
  }
  return node.finish();
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("monitor", argc, argv, run);
}
