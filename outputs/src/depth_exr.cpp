#include "tofpipe/outputs/depth_exr.hpp"

#include <array>
#include <map>
#include <span>
#include <stdexcept>

#include "tofpipe/sim/exr_image.hpp"

namespace tofpipe::outputs {

void write_depth_exr(const std::string& path, const OutputFrame& frame, const std::string& camera) {
  if (!frame.has_range || frame.pixels() == 0) {
    throw std::invalid_argument("write_depth_exr " + path + ": the frame holds no range images");
  }
  const std::size_t n = frame.pixels();
  const std::array<sim::ExrChannelView, 4> channels{{
      {"range", std::span<const float>(frame.range_m.data(), n)},
      {"amplitude", std::span<const float>(frame.amplitude.data(), n)},
      {"confidence", std::span<const float>(frame.confidence.data(), n)},
      {"status", std::span<const float>(frame.status.data(), n)},
  }};
  const std::map<std::string, std::string> attributes{
      {"tofpipe.sequence", std::to_string(frame.sequence)},
      {"tofpipe.stamp_capture_ns", std::to_string(frame.stamp_capture_ns)},
      {"tofpipe.camera", camera},
  };
  sim::write_exr(path, frame.width, frame.height, channels, sim::ExrPixelType::float32, attributes);
}

}  // namespace tofpipe::outputs
