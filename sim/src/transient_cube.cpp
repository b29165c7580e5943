// External transient cubes (transient_cube.hpp): NumPy .npy (H, W, T) and a multi-channel
// OpenEXR layout (one FLOAT channel per time bin, "t0000", "t0001", …; width W, height H,
// scanline; docs/sim-light-transport.md), and their conversion into a TransientImage.
#include "tofpipe/sim/transient_cube.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include "format_text.hpp"

namespace tofpipe::sim {

namespace {

using detail::format_text;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(format_text("transient cube '{}': {}", path, what));
}

void check_values(const std::string& path, const TransientCube& cube) {
  for (std::size_t i = 0; i < cube.values.size(); ++i) {
    const float v = cube.values[i];
    if (!std::isfinite(v) || v < 0.0f) {
      const std::size_t t = i % cube.bins, px = i / cube.bins;
      fail(path, format_text("value {} at (y {}, x {}, bin {}) must be finite and >= 0", v,
                             px / cube.width, px % cube.width, t));
    }
  }
}

// ---- .npy ---------------------------------------------------------------------------------

/// Value of key `key` in a NumPy header dict ("{'descr': '<f4', 'fortran_order': False, ...}"),
/// as the raw text up to the next top-level comma or closing brace.
std::string dict_value(const std::string& path, const std::string& header, const std::string& key) {
  const std::string quoted[2] = {"'" + key + "'", "\"" + key + "\""};
  std::size_t at = std::string::npos;
  for (const auto& q : quoted)
    if ((at = header.find(q)) != std::string::npos) {
      at += q.size();
      break;
    }
  if (at == std::string::npos) fail(path, format_text("npy header has no '{}' field", key));
  at = header.find(':', at);
  if (at == std::string::npos) fail(path, format_text("npy header field '{}' has no value", key));
  ++at;
  int depth = 0;
  std::size_t end = at;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(' || c == '[') ++depth;
    if (c == ')' || c == ']') --depth;
    if (depth == 0 && (c == ',' || c == '}')) break;
  }
  std::string value = header.substr(at, end - at);
  const auto trim = [](std::string& s) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  trim(value);
  if (value.size() >= 2 && (value.front() == '\'' || value.front() == '"'))
    value = value.substr(1, value.size() - 2);
  return value;
}

TransientCube read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file");
  char magic[8] = {};
  in.read(magic, 8);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    fail(path, "not a NumPy .npy file (magic \\x93NUMPY missing)");
  const int major = static_cast<unsigned char>(magic[6]);
  std::uint32_t header_len = 0;
  if (major == 1) {
    unsigned char b[2];
    in.read(reinterpret_cast<char*>(b), 2);
    header_len = b[0] | (std::uint32_t(b[1]) << 8);
  } else if (major == 2 || major == 3) {
    unsigned char b[4];
    in.read(reinterpret_cast<char*>(b), 4);
    header_len = b[0] | (std::uint32_t(b[1]) << 8) | (std::uint32_t(b[2]) << 16) |
                 (std::uint32_t(b[3]) << 24);
  } else {
    fail(path, format_text("npy version {} is not supported (1, 2, 3)", major));
  }
  if (!in || header_len > (1u << 20)) fail(path, "truncated or oversized npy header");
  std::string header(header_len, '\0');
  in.read(header.data(), header_len);
  if (!in) fail(path, "truncated npy header");

  const std::string descr = dict_value(path, header, "descr");
  std::size_t item = 0;
  if (descr == "<f4")
    item = 4;
  else if (descr == "<f8")
    item = 8;
  else
    fail(path, format_text("npy field 'descr' = '{}': must be '<f4' or '<f8' (little-endian "
                           "float32/float64)",
                           descr));
  const std::string fortran = dict_value(path, header, "fortran_order");
  if (fortran != "False")
    fail(path, format_text("npy field 'fortran_order' = {}: must be False (C order)", fortran));
  const std::string shape = dict_value(path, header, "shape");
  std::vector<std::uint64_t> dims;
  {
    std::size_t i = shape.find('(');
    if (i == std::string::npos)
      fail(path, format_text("npy field 'shape' = {}: not a tuple", shape));
    ++i;
    while (i < shape.size()) {
      while (i < shape.size() && (shape[i] == ' ' || shape[i] == ',')) ++i;
      if (i >= shape.size() || shape[i] == ')') break;
      std::size_t used = 0;
      try {
        dims.push_back(std::stoull(shape.substr(i), &used));
      } catch (const std::exception&) {
        fail(path, format_text("npy field 'shape' = {}: not a tuple of integers", shape));
      }
      i += used;
    }
  }
  if (dims.size() != 3)
    fail(path, format_text("npy field 'shape' = {}: must have rank 3 (H, W, T), has rank {}", shape,
                           dims.size()));
  if (dims[0] == 0 || dims[1] == 0 || dims[2] == 0 || dims[0] > 65535 || dims[1] > 65535 ||
      dims[2] > 1000000 || dims[0] * dims[1] * dims[2] > (std::uint64_t(1) << 32))
    fail(path, format_text("npy field 'shape' = {}: sizes must be positive and plausible", shape));

  TransientCube cube;
  cube.height = std::uint32_t(dims[0]);
  cube.width = std::uint32_t(dims[1]);
  cube.bins = std::uint32_t(dims[2]);
  const std::size_t n = std::size_t(dims[0] * dims[1] * dims[2]);
  cube.values.resize(n);
  if (item == 4) {
    in.read(reinterpret_cast<char*>(cube.values.data()), std::streamsize(n * 4));
  } else {
    std::vector<double> raw(n);
    in.read(reinterpret_cast<char*>(raw.data()), std::streamsize(n * 8));
    for (std::size_t i = 0; i < n; ++i) cube.values[i] = float(raw[i]);
  }
  if (!in) fail(path, format_text("npy data truncated: shape {} needs {} bytes", shape, n * item));
  check_values(path, cube);
  return cube;
}

void write_npy(const std::string& path, const TransientCube& cube) {
  // Built by concatenation: format_text would take the dict's braces for placeholders.
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(cube.height) + ", " + std::to_string(cube.width) + ", " +
                       std::to_string(cube.bins) + "), }";
  // Magic (6) + version (2) + length (2) + header + '\n' padded to a multiple of 64 bytes.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  if (!out) fail(path, "cannot create the file");
  const char preamble[8] = {'\x93', 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.write(preamble, 8);
  const unsigned char len[2] = {static_cast<unsigned char>(header.size() & 0xff),
                                static_cast<unsigned char>(header.size() >> 8)};
  out.write(reinterpret_cast<const char*>(len), 2);
  out.write(header.data(), std::streamsize(header.size()));
  out.write(reinterpret_cast<const char*>(cube.values.data()),
            std::streamsize(cube.values.size() * sizeof(float)));
  if (!out) fail(path, "write failed");
}

// ---- OpenEXR --------------------------------------------------------------------------------

/// "t0000", "t0001", …: four digits at least (more beyond 9999 bins).
std::string bin_channel(std::uint32_t t) {
  std::string digits = std::to_string(t);
  if (digits.size() < 4) digits.insert(0, 4 - digits.size(), '0');
  return "t" + digits;
}

TransientCube read_exr(const std::string& path) {
  TransientCube cube;
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    cube.width = std::uint32_t(dw.max.x - dw.min.x + 1);
    cube.height = std::uint32_t(dw.max.y - dw.min.y + 1);
    std::map<std::uint32_t, std::string> by_bin;
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
      const std::string name = it.name();
      const bool digits =
          name.size() >= 5 && name[0] == 't' &&
          std::all_of(name.begin() + 1, name.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!digits)
        fail(path, format_text("EXR channel '{}': a transient cube has only channels t0000..tNNNN "
                               "(one per time bin)",
                               name));
      by_bin[std::uint32_t(std::stoul(name.substr(1)))] = name;
    }
    if (by_bin.empty()) fail(path, "EXR has no channels t0000..tNNNN");
    cube.bins = std::uint32_t(by_bin.size());
    if (by_bin.rbegin()->first != cube.bins - 1)
      fail(path, format_text("EXR channels must be t0000..t{} without gaps (highest is '{}')",
                             cube.bins - 1, by_bin.rbegin()->second));
    cube.values.assign(std::size_t(cube.width) * cube.height * cube.bins, 0.0f);
    Imf::FrameBuffer fb;
    const std::size_t xs = sizeof(float) * cube.bins, ys = xs * cube.width;
    char* origin = reinterpret_cast<char*>(cube.values.data()) -
                   std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(xs) -
                   std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(ys);
    for (const auto& [t, name] : by_bin)
      fb.insert(name.c_str(), Imf::Slice(Imf::FLOAT, origin + t * sizeof(float), xs, ys));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind("transient cube '", 0) == 0) throw;
    fail(path, format_text("cannot read as OpenEXR: {}", what));
  } catch (const std::exception& e) {
    fail(path, format_text("cannot read as OpenEXR: {}", e.what()));
  }
  check_values(path, cube);
  return cube;
}

void write_exr(const std::string& path, const TransientCube& cube) {
  try {
    Imf::Header header(int(cube.width), int(cube.height));
    for (std::uint32_t t = 0; t < cube.bins; ++t)
      header.channels().insert(bin_channel(t), Imf::Channel(Imf::FLOAT));
    Imf::FrameBuffer fb;
    const std::size_t xs = sizeof(float) * cube.bins, ys = xs * cube.width;
    char* base = const_cast<char*>(reinterpret_cast<const char*>(cube.values.data()));
    for (std::uint32_t t = 0; t < cube.bins; ++t)
      fb.insert(bin_channel(t), Imf::Slice(Imf::FLOAT, base + t * sizeof(float), xs, ys));
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(int(cube.height));
  } catch (const std::exception& e) {
    fail(path, format_text("cannot write OpenEXR: {}", e.what()));
  }
}

}  // namespace

TransientCube read_transient_cube(const std::string& path, CubeFormat format) {
  return format == CubeFormat::npy ? read_npy(path) : read_exr(path);
}

void write_transient_cube(const std::string& path, CubeFormat format, const TransientCube& cube) {
  if (cube.width == 0 || cube.height == 0 || cube.bins == 0 ||
      cube.values.size() != std::size_t(cube.width) * cube.height * cube.bins)
    fail(path, format_text("cube {}x{}x{} with {} values is inconsistent", cube.width, cube.height,
                           cube.bins, cube.values.size()));
  if (format == CubeFormat::npy)
    write_npy(path, cube);
  else
    write_exr(path, cube);
}

void transient_image_from_cube(const TransientCube& cube, const TransientCubeSpec& spec,
                               std::uint8_t light, TransientImage& out,
                               double first_return_fraction) {
  if (cube.values.size() != std::size_t(cube.width) * cube.height * cube.bins || cube.bins == 0)
    throw std::invalid_argument(format_text("transient cube '{}': {}x{}x{} with {} values",
                                            spec.path, cube.width, cube.height, cube.bins,
                                            cube.values.size()));
  if (!(spec.bin_width_m > 0.0) || !(spec.scale >= 0.0))
    throw std::invalid_argument(
        format_text("transient cube '{}': bin_width_m = {} must be > 0 and scale = {} >= 0",
                    spec.path, spec.bin_width_m, spec.scale));
  out.resize(cube.width, cube.height);
  out.bin_start_m = spec.start_m;
  out.bin_width_m = spec.bin_width_m;
  out.bin_count = cube.bins;
  out.bin_lights.assign(1, light);
  // One block: the cube's [(y·W + x)·T + t] is the image's [(0·pixels + p)·bin_count + b].
  out.bins.resize(cube.values.size());
  for (std::size_t i = 0; i < cube.values.size(); ++i)
    out.bins[i] = float(double(cube.values[i]) * spec.scale);
  // Ground truth: the first bin reaching `fraction` of the pixel's peak is the first surface
  // (range = its centre's path length / 2); that bin and the contiguous bins above the threshold
  // after it are the direct component, everything else indirect.
  for (std::size_t p = 0; p < out.pixel_count(); ++p) {
    const float* v = out.bins.data() + p * cube.bins;
    double peak = 0, total = 0;
    for (std::uint32_t t = 0; t < cube.bins; ++t) {
      peak = std::max(peak, double(v[t]));
      total += v[t];
    }
    if (!(peak > 0.0)) continue;
    const double threshold = first_return_fraction * peak;
    std::uint32_t first = 0;
    while (first < cube.bins && !(v[first] > 0.0f && v[first] >= threshold)) ++first;
    double direct = 0;
    for (std::uint32_t t = first; t < cube.bins && v[t] >= threshold && v[t] > 0.0f; ++t)
      direct += v[t];
    out.first_range_m[p] = float(0.5 * (spec.start_m + (first + 0.5) * spec.bin_width_m));
    out.direct[p] = float(direct);
    out.indirect[p] = float(std::max(0.0, total - direct));
  }
}

}  // namespace tofpipe::sim
