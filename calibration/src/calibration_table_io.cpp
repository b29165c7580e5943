#include "tofpipe/calibration/calibration_table_io.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <fmt/format.h>

#include <cmath>
#include <exception>
#include <stdexcept>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::calibration {
namespace {

constexpr int kFormatVersion = 1;

std::string channel_name(std::uint32_t j, bool imaginary) {
  return fmt::format("c{}.{}", j, imaginary ? "im" : "re");
}

std::runtime_error file_error(const std::string& path, const std::string& what) {
  return std::runtime_error(fmt::format("calibration table '{}': {}", path, what));
}

template <class Attribute>
auto required(const Imf::Header& header, const std::string& path, const char* name) {
  const auto* attribute = header.findTypedAttribute<Attribute>(name);
  if (!attribute) {
    const bool present = header.find(name) != header.end();
    throw file_error(path, present ? fmt::format("attribute '{}' has the wrong type", name)
                                   : fmt::format("attribute '{}' is missing", name));
  }
  return attribute->value();
}

}  // namespace

void write_calibration_table(const CalibrationTable& table, const std::string& path) {
  const std::size_t n = table.pixel_count();
  if (n == 0 || table.c_re.size() != (std::size_t(table.m) + 1) * n ||
      table.c_im.size() != table.c_re.size())
    throw file_error(path, fmt::format("cannot write: {}×{} table with m = {} holds {} values",
                                       table.width, table.height, table.m, table.c_re.size()));
  try {
    Imf::Header header(int(table.width), int(table.height));
    header.compression() = Imf::ZIP_COMPRESSION;
    header.insert("tofpipe.format_version", Imf::IntAttribute(kFormatVersion));
    header.insert("tofpipe.m", Imf::IntAttribute(int(table.m)));
    header.insert("tofpipe.base_frequency_hz", Imf::DoubleAttribute(table.base_frequency_hz));
    header.insert("tofpipe.zeroth_moment",
                  Imf::StringAttribute(std::string(to_string(table.zeroth))));
    header.insert("tofpipe.zeroth_frequency_hz", Imf::DoubleAttribute(table.zeroth_frequency_hz));
    header.insert("tofpipe.calibration_path_m", Imf::DoubleAttribute(table.calibration_path_m));
    header.insert("tofpipe.takes", Imf::IntAttribute(int(table.takes)));
    header.insert("tofpipe.phase_scheme", Imf::IntAttribute(int(table.phase_scheme)));
    header.insert("tofpipe.phase_steps", Imf::IntAttribute(int(table.phase_steps)));
    Imf::FrameBuffer frame;
    const std::size_t row = sizeof(float) * table.width;
    for (std::uint32_t j = 0; j <= table.m; ++j) {
      for (bool imaginary : {false, true}) {
        const std::string name = channel_name(j, imaginary);
        header.channels().insert(name, Imf::Channel(Imf::FLOAT));
        const float* plane = (imaginary ? table.c_im : table.c_re).data() + j * n;
        frame.insert(name,
                     Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(plane)),
                                sizeof(float), row));
      }
    }
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(int(table.height));
  } catch (const std::exception& e) {
    throw file_error(path, fmt::format("cannot write: {}", e.what()));
  }
}

CalibrationTable read_calibration_table(const std::string& path) {
  CalibrationTable table;
  table.source = path;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const long width = long(window.max.x) - window.min.x + 1;
    const long height = long(window.max.y) - window.min.y + 1;
    if (width < 1 || height < 1 || width > long(msgs::Limits::MAX_WIDTH) ||
        height > long(msgs::Limits::MAX_HEIGHT))
      throw file_error(path, fmt::format("data window {}×{} is outside 1..{}×1..{}", width, height,
                                         msgs::Limits::MAX_WIDTH, msgs::Limits::MAX_HEIGHT));
    const int version = required<Imf::IntAttribute>(header, path, "tofpipe.format_version");
    if (version != kFormatVersion)
      throw file_error(path, fmt::format("attribute 'tofpipe.format_version' is {}, expected {}",
                                         version, kFormatVersion));
    const int m = required<Imf::IntAttribute>(header, path, "tofpipe.m");
    if (m < 1 || m > int(msgs::Limits::MAX_ORDER))
      throw file_error(path, fmt::format("attribute 'tofpipe.m' is {}, must be 1..{}", m,
                                         msgs::Limits::MAX_ORDER));
    const std::string zeroth =
        required<Imf::StringAttribute>(header, path, "tofpipe.zeroth_moment");
    const auto mode = zeroth_moment_from_string(zeroth);
    if (!mode)
      throw file_error(path, fmt::format("attribute 'tofpipe.zeroth_moment' is '{}', expected "
                                         "low_frequency, unmodulated or estimated",
                                         zeroth));
    const int takes = required<Imf::IntAttribute>(header, path, "tofpipe.takes");
    const int scheme = required<Imf::IntAttribute>(header, path, "tofpipe.phase_scheme");
    const int steps = required<Imf::IntAttribute>(header, path, "tofpipe.phase_steps");
    if (takes < 0 || scheme < 0 || steps < 0)
      throw file_error(path, fmt::format("attributes tofpipe.takes {} / tofpipe.phase_scheme {} "
                                         "/ tofpipe.phase_steps {} must be >= 0",
                                         takes, scheme, steps));
    table.width = std::uint32_t(width);
    table.height = std::uint32_t(height);
    table.m = std::uint32_t(m);
    table.zeroth = *mode;
    table.base_frequency_hz =
        required<Imf::DoubleAttribute>(header, path, "tofpipe.base_frequency_hz");
    table.zeroth_frequency_hz =
        required<Imf::DoubleAttribute>(header, path, "tofpipe.zeroth_frequency_hz");
    table.calibration_path_m =
        required<Imf::DoubleAttribute>(header, path, "tofpipe.calibration_path_m");
    table.takes = std::uint32_t(takes);
    table.phase_scheme = std::uint32_t(scheme);
    table.phase_steps = std::uint32_t(steps);
    if (!(table.base_frequency_hz > 0) || !std::isfinite(table.base_frequency_hz))
      throw file_error(path, fmt::format("attribute 'tofpipe.base_frequency_hz' is {}, must be "
                                         "> 0",
                                         table.base_frequency_hz));

    const std::size_t n = table.pixel_count();
    table.c_re.assign((table.m + 1) * n, 0.0f);
    table.c_im.assign((table.m + 1) * n, 0.0f);
    Imf::FrameBuffer frame;
    const std::size_t row = sizeof(float) * table.width;
    const std::ptrdiff_t origin = std::ptrdiff_t(window.min.y) * width + window.min.x;
    for (std::uint32_t j = 0; j <= table.m; ++j) {
      for (bool imaginary : {false, true}) {
        const std::string name = channel_name(j, imaginary);
        const Imf::Channel* channel = header.channels().findChannel(name);
        if (!channel)
          throw file_error(path, fmt::format("channel '{}' is missing (m = {} needs c0..c{} "
                                             ".re/.im)",
                                             name, m, m));
        if (channel->type == Imf::UINT)
          throw file_error(path, fmt::format("channel '{}' is UINT, expected FLOAT", name));
        if (channel->xSampling != 1 || channel->ySampling != 1)
          throw file_error(path, fmt::format("channel '{}' is subsampled ({}, {}), expected 1",
                                             name, channel->xSampling, channel->ySampling));
        float* plane = (imaginary ? table.c_im : table.c_re).data() + j * n;
        frame.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(plane - origin),
                                      sizeof(float), row));
      }
    }
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind("calibration table '", 0) == 0) throw;
    throw file_error(path, what);
  } catch (const std::exception& e) {
    throw file_error(path, e.what());
  }
  return table;
}

CalibrationTable load_calibration_table(const std::string& path, std::uint32_t sensor_width,
                                        std::uint32_t sensor_height, const TableLimits& limits) {
  CalibrationTable table = read_calibration_table(path);
  if (table.width != sensor_width || table.height != sensor_height)
    throw file_error(path, fmt::format("table is {}×{}, sensor is {}×{}", table.width, table.height,
                                       sensor_width, sensor_height));
  const TableReport report = table.validate(limits);
  if (!report.ok) throw file_error(path, report.summary());
  return table;
}

}  // namespace tofpipe::calibration
