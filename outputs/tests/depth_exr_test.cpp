// <stem>_depth.exr reads back through OpenEXR (tofpipe::sim::read_exr) with the documented
// channels (every per-pixel plane of the RangeFrame, the return<k> layers only for k <
// max_returns), values and attributes; garbage in gives a NaN-free file.
#include "tofpipe/outputs/depth_exr.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_frames.hpp"
#include "tofpipe/msgs/limits.hpp"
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

// Known, distinct values per plane and pixel i (exact in float32 for i < 64: small integers
// plus multiples of 1/8 or 1/1024 — the EXR is float32, so read-back is bit exact).
float direct_at(std::size_t i) {
  return 10.0F + static_cast<float>(i);
}
float indirect_at(std::size_t i) {
  return 0.125F * static_cast<float>(i);
}
float lower_at(std::size_t i) {
  return 2.0F + static_cast<float>(i) / 1024.0F;
}
float upper_at(std::size_t i) {
  return 3.0F + static_cast<float>(i) / 1024.0F;
}
float return_range_at(std::uint32_t k, std::size_t i) {
  return 1.0F + static_cast<float>(k) + static_cast<float>(i) / 1024.0F;
}
float return_weight_at(std::uint32_t k, std::size_t i) {
  return 100.0F * static_cast<float>(k + 1) + static_cast<float>(i);
}

TEST(DepthExr, WritesEveryPlaneAndOnlyTheReturnsInUse) {
  constexpr std::uint32_t kW = 6, kH = 4, kReturns = 3;
  constexpr std::size_t kN = kW * kH;
  const fs::path dir = temp_dir("depth_exr_planes");
  auto range = testing::make_range(kW, kH, 9, 42);
  range->max_returns = kReturns;
  for (std::size_t i = 0; i < kN; ++i) {
    range->direct[i] = direct_at(i);
    range->indirect[i] = indirect_at(i);
    range->range_lower_m[i] = lower_at(i);
    range->range_upper_m[i] = upper_at(i);
    range->return_count[i] = static_cast<std::uint8_t>(i % (kReturns + 1));  // 0..3
    // All MAX_RETURNS planes hold data; only the first kReturns may reach the file.
    for (std::uint32_t k = 0; k < msgs::Limits::MAX_RETURNS; ++k) {
      range->returns_range_m[k * kN + i] = return_range_at(k, i);
      range->returns_weight[k * kN + i] = return_weight_at(k, i);
    }
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  range->direct[5] = nan;
  range->indirect[6] = std::numeric_limits<float>::infinity();
  range->range_lower_m[7] = nan;
  range->range_upper_m[8] = -std::numeric_limits<float>::infinity();
  range->returns_range_m[1 * kN + 9] = nan;  // return 1, pixel 9
  range->returns_weight[2 * kN + 10] = nan;  // return 2, pixel 10
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  const std::string path = (dir / "cam_000009_depth.exr").string();
  write_depth_exr(path, frame, "tof0");

  const sim::ExrImage image = sim::read_exr(path);
  // OpenEXR stores channel names sorted (std::string order); return3.* (unused) absent.
  const std::vector<std::string> expected{
      "amplitude",      "confidence",    "direct",         "indirect",       "range",
      "range_lower",    "range_upper",   "return0.range",  "return0.weight", "return1.range",
      "return1.weight", "return2.range", "return2.weight", "return_count",   "status"};
  EXPECT_EQ(image.channel_names, expected);
  EXPECT_EQ(image.channels.count("return3.range"), 0U);
  EXPECT_EQ(image.channels.count("return3.weight"), 0U);
  EXPECT_EQ(image.attributes.at("tofpipe.max_returns"), "3");

  const auto& r = image.channel("range", path);
  const auto& a = image.channel("amplitude", path);
  const auto& d = image.channel("direct", path);
  const auto& g = image.channel("indirect", path);
  const auto& lo = image.channel("range_lower", path);
  const auto& hi = image.channel("range_upper", path);
  const auto& count = image.channel("return_count", path);
  ASSERT_EQ(d.size(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    const auto u = static_cast<std::uint32_t>(i % kW), v = static_cast<std::uint32_t>(i / kW);
    EXPECT_EQ(r[i], testing::pattern_range(u, v)) << i;
    EXPECT_EQ(a[i], 100.0F + static_cast<float>(u)) << i;
    EXPECT_EQ(d[i], i == 5 ? 0.0F : direct_at(i)) << i;  // NaN → 0
    EXPECT_EQ(g[i], i == 6 ? 0.0F : indirect_at(i)) << i;
    EXPECT_EQ(lo[i], i == 7 ? 0.0F : lower_at(i)) << i;
    EXPECT_EQ(hi[i], i == 8 ? 0.0F : upper_at(i)) << i;
    EXPECT_EQ(count[i], static_cast<float>(i % (kReturns + 1))) << i;
    for (std::uint32_t k = 0; k < kReturns; ++k) {
      const std::string layer = "return" + std::to_string(k);
      const float rr = image.channel(layer + ".range", path)[i];
      const float rw = image.channel(layer + ".weight", path)[i];
      EXPECT_EQ(rr, k == 1 && i == 9 ? 0.0F : return_range_at(k, i)) << layer << " " << i;
      EXPECT_EQ(rw, k == 2 && i == 10 ? 0.0F : return_weight_at(k, i)) << layer << " " << i;
    }
  }
}

TEST(DepthExr, ASingleReturnFrameHoldsOneReturnLayer) {
  const fs::path dir = temp_dir("depth_exr_one_return");
  auto range = testing::make_range(5, 3, 2, 2);  // max_returns = 1, as the range node's default
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  const std::string path = (dir / "one_depth.exr").string();
  write_depth_exr(path, frame, "cam");
  sim::ExrImage image = sim::read_exr(path);
  EXPECT_EQ(image.channel_names.size(), 11U);  // 9 images + return0.range, return0.weight
  EXPECT_EQ(image.attributes.at("tofpipe.max_returns"), "1");
  EXPECT_EQ(image.channel("return0.range", path), image.channel("range", path));
  EXPECT_EQ(image.channel("return0.weight", path), image.channel("amplitude", path));
  EXPECT_EQ(image.channels.count("return1.range"), 0U);

  range->max_returns = 0;  // no per-return planes at all: the 9 images only
  ASSERT_TRUE(frame.copy_range(*range));
  write_depth_exr(path, frame, "cam");
  image = sim::read_exr(path);
  EXPECT_EQ(image.channel_names.size(), 9U);
  EXPECT_EQ(image.channels.count("return0.range"), 0U);
  EXPECT_EQ(image.attributes.at("tofpipe.max_returns"), "0");
}

TEST(DepthExr, GarbageInputGivesAFiniteFile) {
  const fs::path dir = temp_dir("depth_exr_garbage");
  auto range = testing::make_range(8, 8, 1, 1);
  range->max_returns = 200;  // clamped to msgs::Limits::MAX_RETURNS
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < 64; i += 3) {
    range->range_m[i] = nan;
    range->amplitude[i + 1] = inf;
    range->confidence[i + 2] = -inf;
    range->status[i] = 200;
    range->direct[i] = inf;
    range->indirect[i + 1] = nan;
    range->range_lower_m[i + 2] = nan;
    range->range_upper_m[i] = -inf;
    range->return_count[i + 1] = 255;
    for (std::size_t k = 0; k < msgs::Limits::MAX_RETURNS; ++k) {
      range->returns_range_m[k * 64 + i] = nan;
      range->returns_weight[k * 64 + i + 1] = -inf;
    }
  }
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  const std::string path = (dir / "garbage_depth.exr").string();
  write_depth_exr(path, frame, "cam");
  const sim::ExrImage image = sim::read_exr(path);
  EXPECT_EQ(image.channel_names.size(), 9U + 2U * msgs::Limits::MAX_RETURNS);
  EXPECT_EQ(image.attributes.at("tofpipe.max_returns"), std::to_string(msgs::Limits::MAX_RETURNS));
  EXPECT_EQ(image.channel("return_count", path)[1], 255.0F);  // as found, uint8 exact in float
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
  frame.max_returns = msgs::Limits::MAX_RETURNS + 1;  // hand-set past the planes allocated
  try {
    write_depth_exr("/tmp/never.exr", frame, "cam");
    FAIL() << "max_returns beyond msgs::Limits accepted";
  } catch (const std::invalid_argument& e) {
    const std::string expected = "max_returns " + std::to_string(msgs::Limits::MAX_RETURNS + 1);
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  frame.max_returns = 1;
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
