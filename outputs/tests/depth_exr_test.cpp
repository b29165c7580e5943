// <stem>_depth.exr reads back through OpenEXR (tofpipe::sim::read_exr) with the documented
// channels, values and attributes; garbage in gives a NaN-free file.
#include "tofpipe/outputs/depth_exr.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "test_frames.hpp"
#include "tofpipe/sim/exr_image.hpp"

namespace tofpipe::outputs {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / ("tofpipe_outputs_" + std::string(name));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(DepthExr, ReadsBackChannelsValuesAndAttributes) {
  const fs::path dir = temp_dir("depth_exr");
  auto range = testing::make_range(16, 8, 77, 5'000'000'123);
  range->status[17] = static_cast<std::uint8_t>(core::PixelStatus::saturated);
  range->confidence[3] = 0.75F;
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  const std::string path = (dir / "cam_000077_depth.exr").string();
  write_depth_exr(path, frame, "tof0");

  const sim::ExrImage image = sim::read_exr(path);
  EXPECT_EQ(image.width, 16U);
  EXPECT_EQ(image.height, 8U);
  const auto& r = image.channel("range", path);
  const auto& a = image.channel("amplitude", path);
  const auto& c = image.channel("confidence", path);
  const auto& s = image.channel("status", path);
  ASSERT_EQ(r.size(), 128U);
  for (std::uint32_t v = 0; v < 8; ++v) {
    for (std::uint32_t u = 0; u < 16; ++u) {
      EXPECT_EQ(r[v * 16 + u], testing::pattern_range(u, v));  // float32: bit exact
      EXPECT_EQ(a[v * 16 + u], 100.0F + static_cast<float>(u));
    }
  }
  EXPECT_EQ(c[3], 0.75F);
  EXPECT_EQ(c[4], 0.5F);
  EXPECT_EQ(s[17], 3.0F);  // PixelStatus::saturated
  EXPECT_EQ(s[16], 0.0F);
  EXPECT_EQ(image.attributes.at("tofpipe.sequence"), "77");
  EXPECT_EQ(image.attributes.at("tofpipe.stamp_capture_ns"), "5000000123");
  EXPECT_EQ(image.attributes.at("tofpipe.camera"), "tof0");
}

TEST(DepthExr, GarbageInputGivesAFiniteFile) {
  const fs::path dir = temp_dir("depth_exr_garbage");
  auto range = testing::make_range(8, 8, 1, 1);
  for (std::size_t i = 0; i < 64; i += 3) {
    range->range_m[i] = std::numeric_limits<float>::quiet_NaN();
    range->amplitude[i + 1] = std::numeric_limits<float>::infinity();
    range->confidence[i + 2] = -std::numeric_limits<float>::infinity();
    range->status[i] = 200;
  }
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  const std::string path = (dir / "garbage_depth.exr").string();
  write_depth_exr(path, frame, "cam");
  const sim::ExrImage image = sim::read_exr(path);
  for (const auto& [name, values] : image.channels) {
    for (std::size_t i = 0; i < values.size(); ++i) {
      EXPECT_TRUE(std::isfinite(values[i])) << name << "[" << i << "]";
    }
  }
}

TEST(DepthExr, RefusesAnEmptyFrameAndNamesAnUnwritablePath) {
  OutputFrame frame;
  EXPECT_THROW(write_depth_exr("/tmp/never.exr", frame, "cam"), std::invalid_argument);
  auto range = testing::make_range(4, 4, 1, 1);
  ASSERT_TRUE(frame.copy_range(*range));
  try {
    write_depth_exr("/nonexistent_dir_tofpipe/x.exr", frame, "cam");
    FAIL() << "wrote into a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_tofpipe/x.exr"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tofpipe::outputs
