#include "tofpipe/outputs/depth_exr.hpp"

#include <map>
#include <span>
#include <stdexcept>
#include <vector>

#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/sim/exr_image.hpp"

namespace tofpipe::outputs {

void write_depth_exr(const std::string& path, const OutputFrame& frame, const std::string& camera) {
  if (!frame.has_range || frame.pixels() == 0) {
    throw std::invalid_argument("write_depth_exr " + path + ": the frame holds no range images");
  }
  // OutputFrame::copy_range clamps it; a hand-filled frame beyond the planes allocated is refused
  // rather than read past the buffers.
  if (frame.max_returns > msgs::Limits::MAX_RETURNS) {
    throw std::invalid_argument("write_depth_exr " + path + ": max_returns " +
                                std::to_string(frame.max_returns) + " exceeds " +
                                std::to_string(msgs::Limits::MAX_RETURNS));
  }
  const std::size_t n = frame.pixels();
  auto plane = [n](const std::vector<float>& values) {
    return std::span<const float>(values.data(), n);
  };
  // 9 images + 2 per return in use; the writer thread may allocate (not the receive path).
  std::vector<sim::ExrChannelView> channels{
      {"range", plane(frame.range_m)},
      {"amplitude", plane(frame.amplitude)},
      {"direct", plane(frame.direct)},
      {"indirect", plane(frame.indirect)},
      {"confidence", plane(frame.confidence)},
      {"range_lower", plane(frame.range_lower_m)},
      {"range_upper", plane(frame.range_upper_m)},
      {"return_count", plane(frame.return_count)},
      {"status", plane(frame.status)},
  };
  // OpenEXR layer naming "layer.channel" (tools group return<k>.range / return<k>.weight as the
  // layer return<k>), the same names as sim's ground-truth EXR so the two files compare by name.
  for (std::uint32_t k = 0; k < frame.max_returns; ++k) {
    const std::string layer = "return" + std::to_string(k);
    channels.push_back({layer + ".range", frame.return_range_plane(k)});
    channels.push_back({layer + ".weight", frame.return_weight_plane(k)});
  }
  const std::map<std::string, std::string> attributes{
      {"tofpipe.sequence", std::to_string(frame.sequence)},
      {"tofpipe.stamp_capture_ns", std::to_string(frame.stamp_capture_ns)},
      {"tofpipe.camera", camera},
      {"tofpipe.max_returns", std::to_string(frame.max_returns)},
  };
  sim::write_exr(path, frame.width, frame.height, channels, sim::ExrPixelType::float32, attributes);
}

}  // namespace tofpipe::outputs
