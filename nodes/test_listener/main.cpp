// test_listener: subscribes to MomentFrames, checks every frame's payload against the pattern
// test_talker writes (so a copy, a torn write or a stale chunk shows up as a payload error), and
// logs the topic's statistics (rate, latency, drops) each status period. Exits cleanly after
// `exit_after_frames` frames when that is set.
#include <chrono>
#include <thread>
#include "../test_talker/pattern.hpp"

#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/transport/shared_memory.hpp"

namespace {

using tofpipe::msgs::Limits;
using tofpipe::msgs::MomentFrame;

// Checks pixel 0, the last pixel and a stride through every plane. Returns false on a mismatch.
bool payload_matches(const MomentFrame& frame) noexcept {
  if (frame.width == 0 || frame.width > Limits::MAX_WIDTH || frame.height == 0 ||
      frame.height > Limits::MAX_HEIGHT || frame.m == 0 || frame.m > Limits::MAX_ORDER) {
    return false;
  }
  const std::uint32_t pixels = frame.width * frame.height;
  auto matches = [&](std::uint32_t j, std::uint32_t p) {
    const std::size_t i = static_cast<std::size_t>(j) * pixels + p;
    const float expected = tofpipe::nodes::moment_pattern(frame.header.sequence, j, p);
    return frame.moments_re[i] == expected && frame.moments_im[i] == (j == 0 ? 0.0F : -expected);
  };
  for (std::uint32_t j = 0; j <= frame.m; ++j) {
    for (std::uint32_t p = 0; p < pixels; p += 97) {
      if (!matches(j, p)) return false;
    }
    if (!matches(j, pixels - 1)) return false;
  }
  return true;
}

int run(tofpipe::runtime::Node& node) {
  // ---- setup: parameters ----
  const auto queue = node.declare<std::uint64_t>("queue_capacity", 4, "frames", 1, 64,
                                                 "frames queued before the oldest is dropped");
  const auto exit_after = node.declare<std::uint64_t>(
      "exit_after_frames", 0, "frames", 0, 1'000'000'000, "exit(0) after this many (0: never)");
  const double work_ms = node.declare<double>(
      "work_ms", 0.0, "ms", 0.0, 1000.0, "simulated processing time per frame (a slow consumer)");
  // ---- setup: topics ----
  auto moments = node.subscribe<MomentFrame>("moments", {.queue_capacity = queue});

  std::uint64_t received = 0;
  std::uint64_t payload_errors = 0;
  std::uint64_t first_sequence = 0;
  std::uint64_t last_sequence = 0;
  std::uint64_t status_drops = 0;
  node.on_status([&](const tofpipe::msgs::NodeStatus& status) {
    const auto& t = status.topics[0];
    status_drops = t.drops;
    node.log().info(
        "received {} frames on {}: {:.1f} Hz, latency p50 {:.3f} ms p99 {:.3f} ms, drops {}, "
        "payload errors {}",
        received, moments.topic(), t.rate_hz, t.latency_p50_ms, t.latency_p99_ms, t.drops,
        payload_errors);
  });

  // ---- run: one callback per frame ----
  const int code = node.spin(moments, [&](const tofpipe::transport::Sample<MomentFrame>& sample) {
    if (received == 0) {
      // Where the first frame lies: a /dev/shm mapping, i.e. read in place, not copied.
      const auto where = tofpipe::transport::locate_in_shared_memory(&sample.get());
      node.log().info("first frame {}x{} m={} seq {} read in place at {} + {}", sample->width,
                      sample->height, sample->m, sample->header.sequence,
                      where ? where->segment : "<not shared memory>", where ? where->offset : 0);
      first_sequence = sample->header.sequence;
    }
    ++received;
    last_sequence = sample->header.sequence;
    if (work_ms > 0.0) {
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(work_ms));
    }
    if (!payload_matches(sample.get())) {
      ++payload_errors;
      node.set_message("payload mismatch in frame " + std::to_string(sample->header.sequence));
    }
    if (exit_after != 0 && received >= exit_after) tofpipe::runtime::request_shutdown();
  });
  // The last NodeStatus (published by spin's finish) holds the final drop count: with one
  // talker life, drops = (last - first + 1) - received exactly.
  node.log().info("received {} frames in total, {} payload errors; sequences {} to {}, {} dropped",
                  received, payload_errors, first_sequence, last_sequence, status_drops);
  return payload_errors == 0 ? code : tofpipe::runtime::kExitRuntimeFailure;
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("test_listener", argc, argv, run);
}
