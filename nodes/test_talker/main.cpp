// test_talker: publishes synthetic MomentFrames at a configured rate with a capture stamp, for
// the transport, launcher and CLI tests. It is not the simulator: the moments are a checkable
// pattern (pattern.hpp), not physics. `crash_after_frames` makes it abort on purpose so the
// launcher's restart logic can be tested.
#include <cstdlib>

#include "pattern.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/transport/runtime.hpp"

namespace {

using tofpipe::msgs::Limits;
using tofpipe::msgs::MomentFrame;

int run(tofpipe::runtime::Node& node) {
  // ---- setup: parameters ----
  const double rate_hz = node.declare<double>("rate_hz", 30.0, "Hz", 0.1, 1000.0, "frame rate");
  const auto width = node.declare<std::uint32_t>("width", 160, "px", 1, Limits::MAX_WIDTH,
                                                 "frame width (the payload holds up to VGA)");
  const auto height =
      node.declare<std::uint32_t>("height", 120, "px", 1, Limits::MAX_HEIGHT, "frame height");
  const auto m =
      node.declare<std::uint32_t>("m", 8, "", 1, Limits::MAX_ORDER, "harmonics b_1..b_m");
  const double base_frequency_hz = node.declare<double>("base_frequency_hz", 20e6, "Hz", 1e3, 1e9,
                                                        "modulation frequency of harmonic 1");
  const auto sensor_id =
      node.declare<std::uint32_t>("sensor_id", 0, "", 0, Limits::MAX_DEVICES - 1, "camera index");
  const std::string frame_id =
      node.declare_string("frame_id", "camera0_optical", "coordinate frame (REP-103 optical)");
  const auto crash_after_frames = node.declare<std::uint64_t>(
      "crash_after_frames", 0, "frames", 0, 1'000'000'000,
      "abort() after publishing this many frames (0: never); for restart tests");
  // ---- setup: topics ----
  auto moments = node.advertise<MomentFrame>("moments");
  node.log().info("publishing {}x{} m={} MomentFrames at {} Hz on {}", width, height, m, rate_hz,
                  moments.topic());

  // ---- run: one frame per tick ----
  const std::uint32_t pixels = width * height;
  std::uint64_t published = 0;
  return node.spin_at(rate_hz, [&](std::uint64_t tick) {
    auto loan = moments.loan();
    if (!loan) {
      node.set_message("loan failed: " + std::string(tofpipe::transport::to_string(loan.code())));
      return;
    }
    MomentFrame& frame = *loan.value();
    frame.header.stamp_capture_ns = tofpipe::transport::monotonic_now_ns();
    frame.header.sequence = tick;
    frame.header.sensor_id = sensor_id;
    frame.header.capture_plan_id = 0;
    tofpipe::msgs::set_string(frame.header.frame_id, frame_id);
    frame.width = width;
    frame.height = height;
    frame.m = m;
    frame.b0_source = MomentFrame::B0_MEASURED;
    frame.base_frequency_hz = base_frequency_hz;
    // Only the prefix the frame uses is written (planar, stride width*height;
    // msgs/MomentFrame.msg).
    for (std::uint32_t j = 0; j <= m; ++j) {
      float* re = frame.moments_re.data() + static_cast<std::size_t>(j) * pixels;
      float* im = frame.moments_im.data() + static_cast<std::size_t>(j) * pixels;
      for (std::uint32_t p = 0; p < pixels; ++p) {
        re[p] = tofpipe::nodes::moment_pattern(tick, j, p);
        im[p] = j == 0 ? 0.0F : -re[p];  // b_0 is real
      }
    }
    std::fill_n(frame.status.data(), pixels, std::uint8_t{0});
    moments.publish(std::move(loan.value()));
    ++published;
    if (crash_after_frames != 0 && published >= crash_after_frames) {
      node.log().warn("crash_after_frames = {}: aborting on purpose", crash_after_frames);
      std::abort();
    }
  });
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("test_talker", argc, argv, run);
}
