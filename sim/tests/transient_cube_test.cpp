// External transient cubes (transient_cube.hpp, docs/sim-light-transport.md): .npy (NumPy format
// spec 1.0–3.0: magic, header dict with descr / fortran_order / shape, C-order data) and the
// multi-channel EXR layout (one FLOAT channel "tNNNN" per bin) round trip exactly; malformed
// files fail with the file and the field; the cube's ground truth is the first bin reaching the
// fraction of the pixel's peak, range = (start + (b + ½)ΔL)/2; its characteristic function is the
// binned one of transient.hpp.
#include "tofpipe/sim/transient_cube.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/sim/renderer.hpp"

namespace tofpipe::sim {
namespace {

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "tofpipe_transient_cube_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TransientCube sample_cube(std::uint32_t w, std::uint32_t h, std::uint32_t t) {
  TransientCube c;
  c.width = w, c.height = h, c.bins = t;
  c.values.resize(std::size_t(w) * h * t);
  for (std::size_t i = 0; i < c.values.size(); ++i)
    c.values[i] =
        float(0.001 * double((i * 7919) % 1013) + 1e-3 * std::sin(0.1 * double(i)) + 2e-3);
  return c;
}

void expect_equal(const TransientCube& a, const TransientCube& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.bins, b.bins);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)), 0);
}

TEST(TransientCube, NpyRoundTripIsExact) {
  const TransientCube cube = sample_cube(7, 5, 13);
  const std::string path = temp_path("round.npy");
  write_transient_cube(path, CubeFormat::npy, cube);
  expect_equal(read_transient_cube(path, CubeFormat::npy), cube);
  // The header is 64-byte aligned and ends in '\n' (NumPy format 1.0).
  std::ifstream in(path, std::ios::binary);
  char pre[10];
  in.read(pre, 10);
  const std::size_t header_len = std::uint8_t(pre[8]) | (std::size_t(std::uint8_t(pre[9])) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
}

TEST(TransientCube, ExrRoundTripIsExact) {
  const TransientCube cube = sample_cube(6, 4, 11);
  const std::string path = temp_path("round.exr");
  write_transient_cube(path, CubeFormat::exr, cube);
  expect_equal(read_transient_cube(path, CubeFormat::exr), cube);
}

/// A hand-written .npy: version 2.0 (4-byte header length), float64, given header dict.
void write_raw_npy(const std::string& path, const std::string& dict,
                   const std::vector<double>& data, int major = 2) {
  std::string header = dict;
  const std::size_t pre = major == 1 ? 10 : 12;
  header.append((64 - (pre + header.size() + 1) % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY", 6);
  out.put(char(major));
  out.put(0);
  const std::uint32_t n = std::uint32_t(header.size());
  if (major == 1) {
    out.put(char(n & 0xff));
    out.put(char(n >> 8));
  } else {
    for (int k = 0; k < 4; ++k) out.put(char((n >> (8 * k)) & 0xff));
  }
  out.write(header.data(), std::streamsize(header.size()));
  out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * 8));
}

TEST(TransientCube, NpyFloat64Version2IsRead) {
  const std::string path = temp_path("f8.npy");
  std::vector<double> data(2 * 3 * 4);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = 0.25 * double(i);
  write_raw_npy(path, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3, 4), }", data);
  const TransientCube c = read_transient_cube(path, CubeFormat::npy);
  EXPECT_EQ(c.height, 2u);
  EXPECT_EQ(c.width, 3u);
  EXPECT_EQ(c.bins, 4u);
  for (std::size_t i = 0; i < data.size(); ++i) EXPECT_EQ(c.values[i], float(data[i]));
}

void expect_error(const std::string& path, CubeFormat format, const std::string& field) {
  try {
    read_transient_cube(path, format);
    ADD_FAILURE() << "no error for " << path;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(field), std::string::npos) << what;
  }
}

TEST(TransientCube, MalformedNpyNamesTheFileAndField) {
  const std::vector<double> data(24, 1.0);
  const std::string big = temp_path("big_endian.npy");
  write_raw_npy(big, "{'descr': '>f8', 'fortran_order': False, 'shape': (2, 3, 4), }", data);
  expect_error(big, CubeFormat::npy, "descr");
  const std::string ints = temp_path("ints.npy");
  write_raw_npy(ints, "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3, 4), }", data);
  expect_error(ints, CubeFormat::npy, "descr");
  const std::string fortran = temp_path("fortran.npy");
  write_raw_npy(fortran, "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3, 4), }", data);
  expect_error(fortran, CubeFormat::npy, "fortran_order");
  const std::string rank = temp_path("rank2.npy");
  write_raw_npy(rank, "{'descr': '<f8', 'fortran_order': False, 'shape': (6, 4), }", data);
  expect_error(rank, CubeFormat::npy, "shape");
  const std::string truncated = temp_path("truncated.npy");
  write_raw_npy(truncated, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3, 5), }", data,
                1);
  expect_error(truncated, CubeFormat::npy, "truncated");
  const std::string negative = temp_path("negative.npy");
  std::vector<double> bad = data;
  bad[7] = -1.0;
  write_raw_npy(negative, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3, 4), }", bad);
  expect_error(negative, CubeFormat::npy, "bin 3");  // index 7 = (y 0, x 1, bin 3)
  const std::string garbage = temp_path("garbage.npy");
  std::ofstream(garbage) << "not numpy at all";
  expect_error(garbage, CubeFormat::npy, "magic");
  expect_error(temp_path("missing.npy"), CubeFormat::npy, "cannot open");
  expect_error(garbage, CubeFormat::exr, "OpenEXR");
}

TEST(TransientCube, GroundTruthFromTheFirstBinAbovePeakFraction) {
  // Pixel 0: a noise floor below 10 % of the peak, the first return at bins 40–41, a larger
  // indirect bump at 60: first bin ≥ 10 % of the peak is 40 → range (start + 40.5 ΔL)/2.
  TransientCube cube;
  cube.width = 2, cube.height = 1, cube.bins = 80;
  cube.values.assign(2 * 80, 0.0f);
  float* px = cube.values.data();
  for (int b = 0; b < 80; ++b) px[b] = 0.05f;
  px[40] = 0.6f, px[41] = 0.3f, px[60] = 1.0f, px[61] = 0.5f;
  TransientCubeSpec spec;
  spec.path = "in-memory";
  spec.bin_width_m = 0.05;
  spec.start_m = 1.0;
  spec.scale = 2.0;
  TransientImage im;
  transient_image_from_cube(cube, spec, 3, im);
  ASSERT_EQ(im.bin_count, 80u);
  ASSERT_EQ(im.bin_lights.size(), 1u);
  EXPECT_EQ(im.bin_lights[0], 3);
  EXPECT_DOUBLE_EQ(im.bin_start_m, 1.0);
  EXPECT_DOUBLE_EQ(im.bin_width_m, 0.05);
  EXPECT_FLOAT_EQ(im.first_range_m[0], float(0.5 * (1.0 + 40.5 * 0.05)));
  EXPECT_NEAR(im.direct[0], 2.0 * (0.6 + 0.3), 1e-6);
  double total = 0;
  for (int b = 0; b < 80; ++b) total += 2.0 * px[b];
  EXPECT_NEAR(im.indirect[0], total - 1.8, 1e-5);
  EXPECT_EQ(im.first_range_m[1], 0.0f);  // an all-zero pixel sees nothing
  EXPECT_EQ(im.direct[1], 0.0f);
  // The characteristic function is the binned one: Σ w_b e^{iκ(L_0 + (b+½)ΔL)} sinc(κΔL/2).
  const double f = 23e6, kappa = 2 * std::numbers::pi * f / core::kSpeedOfLight;
  std::complex<double> expected = 0;
  for (int b = 0; b < 80; ++b)
    expected += 2.0 * double(px[b]) * std::polar(1.0, kappa * (1.0 + (b + 0.5) * 0.05));
  expected *= std::sin(kappa * 0.025) / (kappa * 0.025);
  EXPECT_NEAR(std::abs(characteristic(im, 0, 3, f) - expected), 0.0, 1e-9);
  EXPECT_EQ(std::abs(characteristic(im, 0, 0, f)), 0.0);  // other lights see nothing
}

TEST(TransientCube, RendererReplacesGeometryWithTheCube) {
  // A scene with a transient cube for camera 0 renders exactly transient_image_from_cube.
  const TransientCube cube = sample_cube(5, 4, 9);
  const std::string path = temp_path("scene_cube.npy");
  write_transient_cube(path, CubeFormat::npy, cube);
  Scene s;
  s.name = "cube_scene";
  CameraSpec cam;
  cam.width = 5;
  cam.height = 4;
  s.cameras.push_back(cam);
  LightSpec light;
  s.lights.push_back(light);
  TransientCubeSpec spec;
  spec.path = path;
  spec.bin_width_m = 0.03;
  spec.start_m = 0.5;
  s.transient_cube = spec;
  Renderer renderer(s, 0);
  TransientImage rendered, direct;
  renderer.render(0.0, rendered);
  transient_image_from_cube(cube, spec, 0, direct);
  EXPECT_EQ(rendered.bins, direct.bins);
  EXPECT_EQ(rendered.first_range_m, direct.first_range_m);
  EXPECT_TRUE(rendered.returns.empty());
  // A cube that does not match the camera is refused, naming the file.
  s.cameras[0].width = 6;
  try {
    Renderer wrong(s, 0);
    ADD_FAILURE() << "a 5x4 cube for a 6x4 camera must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tofpipe::sim
