// OpenEXR files of the simulator (`tofpipe sim render`, tests, the benchmark): float or half
// images with named channels, and the two frame files the renderer writes per frame:
//   * raw frame: one FLOAT channel per quad "q00".."qNN" [DN, exact integers], the RawFrame
//     header and every quad's settings as string attributes ("tofpipe.*", the quads as JSON);
//   * ground truth: FLOAT channels "range" [m], "velocity" (m/s), "direct", "indirect" [b_0
//     units], "return_count" [1], and per return r = 0..3 "return<r>.range" [m] and
//     "return<r>.weight" [b_0 units]; the header as attributes.
// OpenEXR stays in the .cpp. Every error is a std::runtime_error naming the file and the problem.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"

namespace tofpipe::sim {

enum class ExrPixelType : std::uint8_t { float32, float16 };

/// One channel to write: width·height values, row-major.
struct ExrChannelView {
  std::string name;
  std::span<const float> values;
};

/// An EXR read back: every channel converted to float, row-major, plus its string attributes.
struct ExrImage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::string> channel_names;  ///< as stored (OpenEXR sorts them by name)
  std::map<std::string, std::vector<float>> channels;
  std::map<std::string, std::string> attributes;  ///< string attributes only

  /// The channel `name`; throws std::runtime_error naming `source` if missing.
  const std::vector<float>& channel(const std::string& name, const std::string& source) const;
};

/// Writes a multi-channel EXR (ZIP compressed). Each channel needs width·height values.
void write_exr(const std::string& path, std::uint32_t width, std::uint32_t height,
               std::span<const ExrChannelView> channels, ExrPixelType type = ExrPixelType::float32,
               const std::map<std::string, std::string>& attributes = {});

/// Reads any EXR with FLOAT, HALF or UINT channels (UINT converted to float).
ExrImage read_exr(const std::string& path);

/// The RawFrame's quads as a JSON array, one object per quad (the sidecar and the attribute).
std::string quad_settings_json(const msgs::RawFrame& raw);

/// Writes raw.quad_count channels q00.. of raw.width × raw.height plus the header attributes.
void write_raw_frame_exr(const std::string& path, const msgs::RawFrame& raw);
/// Reads a file written by write_raw_frame_exr into `raw` (a large message: heap-allocate it).
/// Values outside [0, 65535] or not integers are an error naming the file, channel and pixel.
void read_raw_frame_exr(const std::string& path, msgs::RawFrame& raw);

void write_ground_truth_exr(const std::string& path, const msgs::GroundTruth& truth);
void read_ground_truth_exr(const std::string& path, msgs::GroundTruth& truth);

}  // namespace tofpipe::sim
