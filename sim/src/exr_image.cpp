// OpenEXR reading and writing of the simulator's images (exr_image.hpp).
#include "tofpipe/sim/exr_image.hpp"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "format_text.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::sim {
namespace {

using detail::format_text;
using msgs::Limits;

std::string number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);  // round-trips a double exactly
  return buffer;
}

std::string quad_name(std::uint32_t q) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "q%02u", q);
  return buffer;
}

std::map<std::string, std::string> header_attributes(const msgs::Header& h) {
  return {{"tofpipe.stamp_capture_ns", std::to_string(h.stamp_capture_ns)},
          {"tofpipe.stamp_publish_ns", std::to_string(h.stamp_publish_ns)},
          {"tofpipe.sequence", std::to_string(h.sequence)},
          {"tofpipe.sensor_id", std::to_string(h.sensor_id)},
          {"tofpipe.capture_plan_id", std::to_string(h.capture_plan_id)},
          {"tofpipe.frame_id", std::string(msgs::get_string(h.frame_id))}};
}

const std::string& attribute(const ExrImage& image, const std::string& name,
                             const std::string& path) {
  const auto it = image.attributes.find(name);
  if (it == image.attributes.end()) {
    throw std::runtime_error(path + ": missing attribute '" + name +
                             "' (not written by tofpipe sim render?)");
  }
  return it->second;
}

std::uint64_t unsigned_attribute(const ExrImage& image, const std::string& name,
                                 const std::string& path) {
  const std::string& text = attribute(image, name, path);
  try {
    std::size_t used = 0;
    const unsigned long long v = std::stoull(text, &used);
    if (used != text.size()) throw std::invalid_argument("trailing text");
    return v;
  } catch (const std::exception&) {
    throw std::runtime_error(path + ": attribute '" + name + "': not an unsigned integer ('" +
                             text + "')");
  }
}

void read_header(const ExrImage& image, const std::string& path, msgs::Header& h) {
  h.stamp_capture_ns = unsigned_attribute(image, "tofpipe.stamp_capture_ns", path);
  h.stamp_publish_ns = unsigned_attribute(image, "tofpipe.stamp_publish_ns", path);
  h.sequence = unsigned_attribute(image, "tofpipe.sequence", path);
  h.sensor_id = static_cast<std::uint32_t>(unsigned_attribute(image, "tofpipe.sensor_id", path));
  h.capture_plan_id =
      static_cast<std::uint32_t>(unsigned_attribute(image, "tofpipe.capture_plan_id", path));
  msgs::set_string(h.frame_id, attribute(image, "tofpipe.frame_id", path));
}

void check_size(const ExrImage& image, const std::string& path) {
  if (image.width == 0 || image.height == 0 || image.width > Limits::MAX_WIDTH ||
      image.height > Limits::MAX_HEIGHT) {
    throw std::runtime_error(format_text("{}: image is {}x{}; frames hold 1x1 to {}x{}", path,
                                         image.width, image.height, Limits::MAX_WIDTH,
                                         Limits::MAX_HEIGHT));
  }
}

}  // namespace

const std::vector<float>& ExrImage::channel(const std::string& name,
                                            const std::string& source) const {
  const auto it = channels.find(name);
  if (it == channels.end()) {
    std::string known;
    for (const auto& n : channel_names) known += (known.empty() ? "" : ", ") + n;
    throw std::runtime_error(source + ": no channel '" + name + "' (channels: " + known + ")");
  }
  return it->second;
}

void write_exr(const std::string& path, std::uint32_t width, std::uint32_t height,
               std::span<const ExrChannelView> channels, ExrPixelType type,
               const std::map<std::string, std::string>& attributes) {
  const std::size_t pixels = std::size_t(width) * height;
  if (width == 0 || height == 0) throw std::runtime_error(path + ": cannot write a 0-pixel image");
  if (channels.empty()) throw std::runtime_error(path + ": no channels to write");
  for (const auto& c : channels) {
    if (c.values.size() != pixels) {
      throw std::runtime_error(
          format_text("{}: channel '{}' has {} values, the image {}x{} needs {}", path, c.name,
                      c.values.size(), width, height, pixels));
    }
  }
  try {
    Imf::Header header(static_cast<int>(width), static_cast<int>(height));
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const auto& [name, value] : attributes) {
      header.insert(name, Imf::StringAttribute(value));
    }
    const Imf::PixelType pixel_type = type == ExrPixelType::float16 ? Imf::HALF : Imf::FLOAT;
    std::vector<std::vector<half>> halves;  // converted copies for HALF
    Imf::FrameBuffer frame_buffer;
    for (const auto& c : channels) {
      header.channels().insert(c.name, Imf::Channel(pixel_type));
      if (type == ExrPixelType::float16) {
        halves.emplace_back(c.values.begin(), c.values.end());
        frame_buffer.insert(c.name,
                            Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.back().data()),
                                       sizeof(half), sizeof(half) * width));
      } else {
        // OpenEXR's Slice takes a mutable pointer but only reads it when writing.
        frame_buffer.insert(
            c.name,
            Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(c.values.data())),
                       sizeof(float), sizeof(float) * width));
      }
    }
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(frame_buffer);
    file.writePixels(static_cast<int>(height));
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot write EXR: " + e.what());
  }
}

ExrImage read_exr(const std::string& path) {
  ExrImage image;
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    const int w = window.max.x - window.min.x + 1;
    const int h = window.max.y - window.min.y + 1;
    if (w <= 0 || h <= 0) throw std::runtime_error("empty data window");
    image.width = static_cast<std::uint32_t>(w);
    image.height = static_cast<std::uint32_t>(h);
    const std::size_t pixels = std::size_t(image.width) * image.height;
    Imf::FrameBuffer frame_buffer;
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
      if (it.channel().xSampling != 1 || it.channel().ySampling != 1) {
        throw std::runtime_error(std::string("channel '") + it.name() + "' is subsampled");
      }
      image.channel_names.emplace_back(it.name());
      std::vector<float>& values = image.channels[it.name()];
      values.assign(pixels, 0.0F);
      // Slices address pixel (x, y) at base + x·xStride + y·yStride, with x, y in the data
      // window; FLOAT slices convert HALF and UINT on read.
      char* base =
          reinterpret_cast<char*>(values.data()) - (static_cast<std::ptrdiff_t>(window.min.x) +
                                                    static_cast<std::ptrdiff_t>(window.min.y) * w) *
                                                       static_cast<std::ptrdiff_t>(sizeof(float));
      frame_buffer.insert(it.name(), Imf::Slice(Imf::FLOAT, base, sizeof(float),
                                                sizeof(float) * static_cast<std::size_t>(w)));
    }
    file.setFrameBuffer(frame_buffer);
    file.readPixels(window.min.y, window.max.y);
    for (auto it = file.header().begin(); it != file.header().end(); ++it) {
      if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) {
        image.attributes[it.name()] = s->value();
      }
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot read EXR: " + e.what());
  }
  return image;
}

std::string quad_settings_json(const msgs::RawFrame& raw) {
  std::string out = "[";
  const std::uint32_t count = std::min<std::uint32_t>(raw.quad_count, Limits::MAX_QUADS);
  for (std::uint32_t q = 0; q < count; ++q) {
    const msgs::QuadSettings& s = raw.quads[q];
    out += q == 0 ? "\n" : ",\n";
    out += "  {\"light_frequency_hz\": " + number(s.light_frequency_hz) +
           ", \"sensor_frequency_hz\": " + number(s.sensor_frequency_hz) +
           ", \"phase_rad\": " + number(s.phase_rad) + ", \"amplitude\": " + number(s.amplitude) +
           ", \"exposure_s\": " + number(s.exposure_s) +
           ", \"stamp_exposure_start_ns\": " + std::to_string(s.stamp_exposure_start_ns) +
           ", \"exposure_slot\": " + std::to_string(s.exposure_slot) +
           ", \"frequency_index\": " + std::to_string(s.frequency_index) +
           ", \"phase_scheme\": " + std::to_string(s.phase_scheme) +
           ", \"phase_steps\": " + std::to_string(s.phase_steps) + "}";
  }
  return out + "\n]";
}

void write_raw_frame_exr(const std::string& path, const msgs::RawFrame& raw) {
  const std::size_t pixels = std::size_t(raw.width) * raw.height;
  if (raw.quad_count == 0 || raw.quad_count > Limits::MAX_QUADS || pixels == 0 ||
      pixels > Limits::MAX_PIXELS) {
    throw std::runtime_error(format_text("{}: RawFrame {}x{} with {} quads cannot be written", path,
                                         raw.width, raw.height, raw.quad_count));
  }
  std::vector<float> values(raw.quad_count * pixels);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = raw.quad_images[i];
  std::vector<ExrChannelView> channels;
  for (std::uint32_t q = 0; q < raw.quad_count; ++q) {
    channels.push_back({quad_name(q), std::span<const float>(values.data() + q * pixels, pixels)});
  }
  auto attributes = header_attributes(raw.header);
  attributes["tofpipe.type"] = "RawFrame";
  attributes["tofpipe.saturation_level"] = std::to_string(raw.saturation_level);
  attributes["tofpipe.quad_count"] = std::to_string(raw.quad_count);
  attributes["tofpipe.quads"] = quad_settings_json(raw);
  write_exr(path, raw.width, raw.height, channels, ExrPixelType::float32, attributes);
}

void read_raw_frame_exr(const std::string& path, msgs::RawFrame& raw) {
  const ExrImage image = read_exr(path);
  check_size(image, path);
  const auto count = unsigned_attribute(image, "tofpipe.quad_count", path);
  if (count == 0 || count > Limits::MAX_QUADS) {
    throw std::runtime_error(format_text("{}: attribute 'tofpipe.quad_count' {} must be in [1, {}]",
                                         path, count, Limits::MAX_QUADS));
  }
  read_header(image, path, raw.header);
  raw.width = image.width;
  raw.height = image.height;
  raw.quad_count = static_cast<std::uint32_t>(count);
  raw.saturation_level =
      static_cast<std::uint32_t>(unsigned_attribute(image, "tofpipe.saturation_level", path));
  const std::size_t pixels = std::size_t(raw.width) * raw.height;
  for (std::uint32_t q = 0; q < raw.quad_count; ++q) {
    const std::vector<float>& values = image.channel(quad_name(q), path);
    for (std::size_t p = 0; p < pixels; ++p) {
      const float v = values[p];
      if (!(v >= 0.0F && v <= 65535.0F) || v != std::floor(v)) {
        throw std::runtime_error(format_text("{}: channel {} pixel ({}, {}): {} is not a DN value",
                                             path, quad_name(q), p % raw.width, p / raw.width, v));
      }
      raw.quad_images[q * pixels + p] = static_cast<std::uint16_t>(v);
    }
  }
  // The quads: JSON (a YAML subset) in the attribute, as in the sidecar.
  YAML::Node quads;
  try {
    quads = YAML::Load(attribute(image, "tofpipe.quads", path));
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": attribute 'tofpipe.quads': " + e.what());
  }
  if (!quads.IsSequence() || quads.size() != raw.quad_count) {
    throw std::runtime_error(
        format_text("{}: attribute 'tofpipe.quads' must list {} quads", path, raw.quad_count));
  }
  for (std::uint32_t q = 0; q < Limits::MAX_QUADS; ++q) raw.quads[q] = msgs::QuadSettings{};
  for (std::uint32_t q = 0; q < raw.quad_count; ++q) {
    const YAML::Node n = quads[q];
    try {
      msgs::QuadSettings& s = raw.quads[q];
      s.light_frequency_hz = n["light_frequency_hz"].as<double>();
      s.sensor_frequency_hz = n["sensor_frequency_hz"].as<double>();
      s.phase_rad = n["phase_rad"].as<double>();
      s.amplitude = n["amplitude"].as<float>();
      s.exposure_s = n["exposure_s"].as<float>();
      s.stamp_exposure_start_ns = n["stamp_exposure_start_ns"].as<std::uint64_t>();
      s.exposure_slot = n["exposure_slot"].as<std::uint32_t>();
      s.frequency_index = n["frequency_index"].as<std::uint32_t>();
      s.phase_scheme = n["phase_scheme"].as<std::uint32_t>();
      s.phase_steps = n["phase_steps"].as<std::uint32_t>();
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(
          format_text("{}: attribute 'tofpipe.quads'[{}]: {}", path, q, e.what()));
    }
  }
}

void write_ground_truth_exr(const std::string& path, const msgs::GroundTruth& truth) {
  const std::size_t pixels = std::size_t(truth.width) * truth.height;
  if (pixels == 0 || pixels > Limits::MAX_PIXELS || truth.return_count_max > Limits::MAX_RETURNS) {
    throw std::runtime_error(format_text("{}: GroundTruth {}x{} ({} returns) cannot be written",
                                         path, truth.width, truth.height, truth.return_count_max));
  }
  std::vector<float> counts(pixels);
  for (std::size_t p = 0; p < pixels; ++p) counts[p] = truth.return_count[p];
  std::vector<ExrChannelView> channels = {
      {"range", std::span<const float>(truth.range_m.data(), pixels)},
      {"velocity", std::span<const float>(truth.velocity_mps.data(), pixels)},
      {"direct", std::span<const float>(truth.direct.data(), pixels)},
      {"indirect", std::span<const float>(truth.indirect.data(), pixels)},
      {"return_count", std::span<const float>(counts.data(), pixels)}};
  for (std::uint32_t r = 0; r < Limits::MAX_RETURNS; ++r) {
    channels.push_back({"return" + std::to_string(r) + ".range",
                        std::span<const float>(truth.returns_range_m.data() + r * pixels, pixels)});
    channels.push_back({"return" + std::to_string(r) + ".weight",
                        std::span<const float>(truth.returns_weight.data() + r * pixels, pixels)});
  }
  auto attributes = header_attributes(truth.header);
  attributes["tofpipe.type"] = "GroundTruth";
  attributes["tofpipe.return_count_max"] = std::to_string(truth.return_count_max);
  write_exr(path, truth.width, truth.height, channels, ExrPixelType::float32, attributes);
}

void read_ground_truth_exr(const std::string& path, msgs::GroundTruth& truth) {
  const ExrImage image = read_exr(path);
  check_size(image, path);
  read_header(image, path, truth.header);
  truth.width = image.width;
  truth.height = image.height;
  const auto max_returns = unsigned_attribute(image, "tofpipe.return_count_max", path);
  if (max_returns > Limits::MAX_RETURNS) {
    throw std::runtime_error(
        format_text("{}: attribute 'tofpipe.return_count_max' {} above Limits.MAX_RETURNS {}", path,
                    max_returns, Limits::MAX_RETURNS));
  }
  truth.return_count_max = static_cast<std::uint32_t>(max_returns);
  const std::size_t pixels = std::size_t(truth.width) * truth.height;
  auto copy = [&](const std::string& name, float* out) {
    const std::vector<float>& values = image.channel(name, path);
    std::copy(values.begin(), values.end(), out);
  };
  copy("range", truth.range_m.data());
  copy("velocity", truth.velocity_mps.data());
  copy("direct", truth.direct.data());
  copy("indirect", truth.indirect.data());
  const std::vector<float>& counts = image.channel("return_count", path);
  for (std::size_t p = 0; p < pixels; ++p) {
    if (!(counts[p] >= 0.0F && counts[p] <= 255.0F)) {
      throw std::runtime_error(
          format_text("{}: return_count pixel {}: {} is not in [0, 255]", path, p, counts[p]));
    }
    truth.return_count[p] = static_cast<std::uint8_t>(counts[p]);
  }
  for (std::uint32_t r = 0; r < Limits::MAX_RETURNS; ++r) {
    copy("return" + std::to_string(r) + ".range", truth.returns_range_m.data() + r * pixels);
    copy("return" + std::to_string(r) + ".weight", truth.returns_weight.data() + r * pixels);
  }
}

}  // namespace tofpipe::sim
