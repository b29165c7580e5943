// Colour-mapped PNGs read back with cv::imread: size, the TURBO colours at the ends of the range
// (Google's Turbo table, entries 0 and 255: RGB (48, 18, 59) and (122, 4, 3), as OpenCV 4.6
// ships it), black for masked and non-finite pixels; percentile ranges by nearest rank.
#include "tofpipe/outputs/colour_png.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace tofpipe::outputs {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / ("tofpipe_outputs_" + std::string(name));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void expect_bgr(const cv::Mat& image, int u, int v, int r, int g, int b, int tolerance) {
  const cv::Vec3b px = image.at<cv::Vec3b>(v, u);
  EXPECT_NEAR(px[2], r, tolerance) << "red at (" << u << ", " << v << ")";
  EXPECT_NEAR(px[1], g, tolerance) << "green at (" << u << ", " << v << ")";
  EXPECT_NEAR(px[0], b, tolerance) << "blue at (" << u << ", " << v << ")";
}

TEST(ColourPng, ReadsBackWithTurboEndsAndBlackInvalidPixels) {
  const fs::path dir = temp_dir("colour_png");
  const std::uint32_t width = 20;
  const std::uint32_t height = 10;
  std::vector<float> values(width * height, 2.5F);
  std::vector<std::uint8_t> mask(width * height, 1);
  values[0] = 1.0F;     // (0, 0): the range minimum
  values[1] = 4.0F;     // (1, 0): the maximum
  values[2] = 9.0F;     // (2, 0): beyond: clamped to 255
  values[3] = -3.0F;    // (3, 0): below: clamped to 0
  mask[width + 4] = 0;  // (4, 1): masked
  values[2 * width + 5] = std::numeric_limits<float>::quiet_NaN();  // (5, 2): NaN
  const std::string path = (dir / "depth.png").string();
  write_colour_png(path, values, mask, width, height, {1.0F, 4.0F});

  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << path;
  EXPECT_EQ(image.cols, 20);
  EXPECT_EQ(image.rows, 10);
  EXPECT_EQ(image.type(), CV_8UC3);
  expect_bgr(image, 0, 0, 48, 18, 59, 1);
  expect_bgr(image, 1, 0, 122, 4, 3, 1);
  expect_bgr(image, 2, 0, 122, 4, 3, 1);
  expect_bgr(image, 3, 0, 48, 18, 59, 1);
  expect_bgr(image, 4, 1, 0, 0, 0, 0);
  expect_bgr(image, 5, 2, 0, 0, 0, 0);
  // 2.5 m is level 127.5 → 128: a mid-range TURBO colour, neither end, not black.
  const cv::Vec3b mid = image.at<cv::Vec3b>(5, 10);
  EXPECT_GT(mid[0] + mid[1] + mid[2], 200);
  EXPECT_NE(mid, image.at<cv::Vec3b>(0, 0));
}

TEST(ColourPng, EmptyMaskColoursEveryFinitePixel) {
  const fs::path dir = temp_dir("colour_png_nomask");
  std::vector<float> values(6, 0.0F);
  const std::string path = (dir / "amplitude.png").string();
  write_colour_png(path, values, {}, 3, 2, {0.0F, 1.0F});
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  for (int v = 0; v < 2; ++v) {
    for (int u = 0; u < 3; ++u) expect_bgr(image, u, v, 48, 18, 59, 1);
  }
}

TEST(ColourPng, RejectsBadSizesRangesAndPaths) {
  std::vector<float> values(4, 1.0F);
  EXPECT_THROW(write_colour_png("/tmp/x.png", values, {}, 3, 2, {0.0F, 1.0F}),
               std::invalid_argument);
  EXPECT_THROW(write_colour_png("/tmp/x.png", values, {}, 2, 2, {1.0F, 1.0F}),
               std::invalid_argument);
  EXPECT_THROW(write_colour_png("/tmp/x.png", values, {}, 2, 2,
                                {0.0F, std::numeric_limits<float>::infinity()}),
               std::invalid_argument);
  try {
    write_colour_png("/nonexistent_dir_tofpipe/x.png", values, {}, 2, 2, {0.0F, 1.0F});
    FAIL() << "wrote into a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_tofpipe/x.png"), std::string::npos);
  }
}

TEST(PercentileRange, NearestRankOverMaskedFiniteValues) {
  // 0, 1, ..., 100 (101 values): the p-th percentile by nearest rank is p itself.
  std::vector<float> values(101);
  std::iota(values.begin(), values.end(), 0.0F);
  std::vector<float> scratch;
  const ColourRange r = percentile_range(values, {}, 2.0F, 98.0F, scratch);
  EXPECT_EQ(r.min, 2.0F);
  EXPECT_EQ(r.max, 98.0F);
  // Masking out 0..49 and making 100 NaN leaves 50..99 (50 values).
  std::vector<std::uint8_t> mask(101, 1);
  for (int i = 0; i < 50; ++i) mask[i] = 0;
  values[100] = std::numeric_limits<float>::quiet_NaN();  // now 50..99: 50 values
  const ColourRange half = percentile_range(values, mask, 0.0F, 50.0F, scratch);
  EXPECT_EQ(half.min, 50.0F);
  EXPECT_EQ(half.max, 75.0F);  // rank round(0.5 · 49) = 25 → 75
}

TEST(PercentileRange, DegenerateInputsStillGiveAUsableRange) {
  std::vector<float> scratch;
  std::vector<float> flat(10, 3.0F);
  const ColourRange f = percentile_range(flat, {}, 2.0F, 98.0F, scratch);
  EXPECT_EQ(f.min, 3.0F);
  EXPECT_GT(f.max, f.min);
  std::vector<float> none(5, std::numeric_limits<float>::quiet_NaN());
  const ColourRange n = percentile_range(none, {}, 2.0F, 98.0F, scratch);
  EXPECT_EQ(n.min, 0.0F);
  EXPECT_EQ(n.max, 1.0F);
  EXPECT_THROW(percentile_range(flat, {}, 60.0F, 40.0F, scratch), std::invalid_argument);
}

}  // namespace
}  // namespace tofpipe::outputs
