// EXR files of `tofpipe sim render` (exr_image.hpp): a RawFrame and a GroundTruth written and read
// back are identical (DN values are integers, exact in FLOAT; quad settings round-trip through
// the JSON attribute with 17 significant digits); half images keep 11 bits of mantissa; broken
// files give errors naming the file and the channel.
#include "tofpipe/sim/exr_image.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>

#include <unistd.h>

#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::sim {
namespace {

namespace fs = std::filesystem;
using msgs::Limits;

class ExrImageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tofpipe_exr_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::unique_ptr<msgs::RawFrame> random_raw(std::uint32_t width, std::uint32_t height,
                                           std::uint32_t quads) {
  auto raw = std::make_unique<msgs::RawFrame>();
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> dn(0, 65535);
  raw->header.stamp_capture_ns = 123456789012345ULL;
  raw->header.stamp_publish_ns = 0;
  raw->header.sequence = 17;
  raw->header.sensor_id = 2;
  raw->header.capture_plan_id = 9;
  msgs::set_string(raw->header.frame_id, "cam_left_optical");
  raw->width = width;
  raw->height = height;
  raw->quad_count = quads;
  raw->saturation_level = 4095;
  for (std::uint32_t q = 0; q < quads; ++q) {
    msgs::QuadSettings& s = raw->quads[q];
    s.light_frequency_hz = 23e6 * (1 + q / 4) + 0.1234567891234;
    s.sensor_frequency_hz = s.light_frequency_hz + (q >= 8 ? 1000.0 : 0.0);
    s.phase_rad = (q % 4) * std::numbers::pi / 2.0;
    s.amplitude = 0.75F;
    s.exposure_s = 1e-3F;
    s.stamp_exposure_start_ns = 1000000ULL * q + 5;
    s.exposure_slot = q;
    s.frequency_index = q / 4;
    s.phase_scheme = 2;
    s.phase_steps = 8;
  }
  for (std::size_t i = 0; i < std::size_t(quads) * width * height; ++i) {
    raw->quad_images[i] = static_cast<std::uint16_t>(dn(rng));
  }
  return raw;
}

TEST_F(ExrImageTest, RawFrameRoundTripsExactly) {
  const auto raw = random_raw(37, 23, 12);
  write_raw_frame_exr(path("raw.exr"), *raw);
  auto back = std::make_unique<msgs::RawFrame>();
  read_raw_frame_exr(path("raw.exr"), *back);
  EXPECT_EQ(back->width, 37U);
  EXPECT_EQ(back->height, 23U);
  EXPECT_EQ(back->quad_count, 12U);
  EXPECT_EQ(back->saturation_level, 4095U);
  EXPECT_EQ(back->header.stamp_capture_ns, raw->header.stamp_capture_ns);
  EXPECT_EQ(back->header.sequence, 17U);
  EXPECT_EQ(back->header.sensor_id, 2U);
  EXPECT_EQ(back->header.capture_plan_id, 9U);
  EXPECT_EQ(msgs::get_string(back->header.frame_id), "cam_left_optical");
  EXPECT_EQ(std::memcmp(back->quads.data(), raw->quads.data(), 12 * sizeof(msgs::QuadSettings)), 0);
  EXPECT_EQ(std::memcmp(back->quad_images.data(), raw->quad_images.data(),
                        12 * 37 * 23 * sizeof(std::uint16_t)),
            0);
  // The channels are named q00..q11, one FLOAT per quad.
  const ExrImage image = read_exr(path("raw.exr"));
  ASSERT_EQ(image.channel_names.size(), 12U);
  EXPECT_EQ(image.channel_names.front(), "q00");
  EXPECT_EQ(image.channel_names.back(), "q11");
  EXPECT_EQ(image.channel("q05", "raw")[3], static_cast<float>(raw->quad_images[5 * 37 * 23 + 3]));
}

TEST_F(ExrImageTest, GroundTruthRoundTripsExactly) {
  auto truth = std::make_unique<msgs::GroundTruth>();
  const std::uint32_t w = 20, h = 10;
  const std::size_t pixels = w * h;
  truth->width = w;
  truth->height = h;
  truth->return_count_max = 3;
  truth->header.sequence = 4;
  msgs::set_string(truth->header.frame_id, "camera0_optical");
  for (std::size_t p = 0; p < pixels; ++p) {
    truth->range_m[p] = 1.0F + 0.01F * static_cast<float>(p);
    truth->velocity_mps[p] = -3.5F + static_cast<float>(p % 7);
    truth->direct[p] = 100.0F / static_cast<float>(p + 1);
    truth->indirect[p] = 0.25F * static_cast<float>(p % 3);
    truth->return_count[p] = static_cast<std::uint8_t>(p % 4);
  }
  for (std::size_t i = 0; i < Limits::MAX_RETURNS * pixels; ++i) {
    truth->returns_range_m[i] = 0.5F * static_cast<float>(i);
    truth->returns_weight[i] = 1.0F / static_cast<float>(i + 1);
  }
  write_ground_truth_exr(path("gt.exr"), *truth);
  auto back = std::make_unique<msgs::GroundTruth>();
  read_ground_truth_exr(path("gt.exr"), *back);
  EXPECT_EQ(back->width, w);
  EXPECT_EQ(back->height, h);
  EXPECT_EQ(back->return_count_max, 3U);
  EXPECT_EQ(back->header.sequence, 4U);
  EXPECT_EQ(std::memcmp(back->range_m.data(), truth->range_m.data(), pixels * 4), 0);
  EXPECT_EQ(std::memcmp(back->velocity_mps.data(), truth->velocity_mps.data(), pixels * 4), 0);
  EXPECT_EQ(std::memcmp(back->direct.data(), truth->direct.data(), pixels * 4), 0);
  EXPECT_EQ(std::memcmp(back->indirect.data(), truth->indirect.data(), pixels * 4), 0);
  EXPECT_EQ(std::memcmp(back->return_count.data(), truth->return_count.data(), pixels), 0);
  EXPECT_EQ(std::memcmp(back->returns_range_m.data(), truth->returns_range_m.data(),
                        Limits::MAX_RETURNS * pixels * 4),
            0);
  EXPECT_EQ(std::memcmp(back->returns_weight.data(), truth->returns_weight.data(),
                        Limits::MAX_RETURNS * pixels * 4),
            0);
  const ExrImage image = read_exr(path("gt.exr"));
  for (const char* name : {"range", "velocity", "direct", "indirect", "return_count",
                           "return0.range", "return3.weight"}) {
    EXPECT_TRUE(image.channels.count(name)) << name;
  }
}

TEST_F(ExrImageTest, HalfImagesKeepElevenBitsOfMantissa) {
  std::vector<float> values(64 * 8);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = 0.001F * static_cast<float>(i) + 0.3F;
  const ExrChannelView channels[] = {{"Y", values}};
  write_exr(path("half.exr"), 64, 8, channels, ExrPixelType::float16, {{"note", "half test"}});
  const ExrImage image = read_exr(path("half.exr"));
  EXPECT_EQ(image.attributes.at("note"), "half test");
  const auto& back = image.channel("Y", "half.exr");
  double worst = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    worst = std::max(worst, std::abs(double(back[i]) - values[i]) / values[i]);
  }
  EXPECT_LT(worst, 1.0 / 2048.0);  // half: 10 stored mantissa bits, round to nearest
  EXPECT_GT(worst, 0.0);           // it really was stored as half
}

TEST_F(ExrImageTest, BrokenFilesNameTheFileAndTheProblem) {
  auto raw = std::make_unique<msgs::RawFrame>();
  try {
    read_raw_frame_exr(path("missing.exr"), *raw);
    FAIL() << "no error for a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.exr"), std::string::npos) << e.what();
  }
  // A plain EXR without the tofpipe attributes.
  std::vector<float> values(4 * 4, 1.5F);
  const ExrChannelView channels[] = {{"q00", values}};
  write_exr(path("plain.exr"), 4, 4, channels);
  try {
    read_raw_frame_exr(path("plain.exr"), *raw);
    FAIL() << "no error for a plain EXR";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("plain.exr: missing attribute 'tofpipe.quad_count'"),
              std::string::npos)
        << e.what();
  }
  // Non-integer DN values.
  const auto good = random_raw(4, 4, 1);
  write_raw_frame_exr(path("raw.exr"), *good);
  ExrImage image = read_exr(path("raw.exr"));
  image.channels["q00"][5] = 12.5F;
  const ExrChannelView edited[] = {{"q00", image.channels["q00"]}};
  write_exr(path("edited.exr"), 4, 4, edited, ExrPixelType::float32, image.attributes);
  try {
    read_raw_frame_exr(path("edited.exr"), *raw);
    FAIL() << "no error for 12.5 DN";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("channel q00 pixel (1, 1): 12.5 is not a DN value"),
              std::string::npos)
        << e.what();
  }
  // A missing channel of ground truth.
  auto truth = std::make_unique<msgs::GroundTruth>();
  try {
    read_ground_truth_exr(path("raw.exr"), *truth);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("raw.exr: missing attribute 'tofpipe.return_count_max'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tofpipe::sim
