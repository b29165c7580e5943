// OutputFrame copies sanitise (no NaN reaches a file) and refuse sizes beyond msgs::Limits;
// parse_output_formats accepts the documented list and names what it rejects.
#include "tofpipe/outputs/output_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "test_frames.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/outputs/output_formats.hpp"

namespace tofpipe::outputs {
namespace {

using testing::make_cloud;
using testing::make_range;

TEST(OutputFrame, CopiesTheRangeImagesAndIdentity) {
  const auto range = make_range(8, 4, 42, 123456789);
  range->status[5] = static_cast<std::uint8_t>(core::PixelStatus::no_signal);
  range->status[6] = static_cast<std::uint8_t>(core::PixelStatus::biased);
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  EXPECT_TRUE(frame.has_range);
  EXPECT_FALSE(frame.has_cloud);
  EXPECT_EQ(frame.sequence, 42U);
  EXPECT_EQ(frame.stamp_capture_ns, 123456789U);
  EXPECT_EQ(frame.pixels(), 32U);
  EXPECT_FLOAT_EQ(frame.range_m[9], testing::pattern_range(1, 1));
  EXPECT_FLOAT_EQ(frame.amplitude[3], 103.0F);
  EXPECT_FLOAT_EQ(frame.status[5], 4.0F);
  EXPECT_EQ(frame.usable[5], 0);  // no_signal: not a measurement
  EXPECT_EQ(frame.usable[6], 1);  // biased: still a measurement (seed 000 Sec. 4.3)
  EXPECT_EQ(frame.usable[7], 1);
  EXPECT_EQ(frame.max_returns, 1U);
  EXPECT_FLOAT_EQ(frame.return_range_plane(0)[9], testing::pattern_range(1, 1));
  EXPECT_FLOAT_EQ(frame.return_weight_plane(0)[3], 103.0F);
  EXPECT_EQ(frame.return_count[9], 1.0F);
}

// The receive path may neither throw nor allocate (the buffers are sized in the constructor).
static_assert(noexcept(std::declval<OutputFrame&>().copy_range(std::declval<msgs::RangeFrame&>())));

TEST(OutputFrame, CopiesEveryPlaneOfTheRangeFrame) {
  constexpr std::uint32_t kW = 4, kH = 3;
  constexpr std::size_t kN = kW * kH;
  const auto range = make_range(kW, kH, 3, 3);
  range->max_returns = 2;
  for (std::size_t i = 0; i < kN; ++i) {
    range->direct[i] = 1.0F + static_cast<float>(i);
    range->indirect[i] = 0.5F * static_cast<float>(i);
    range->range_lower_m[i] = 2.0F + static_cast<float>(i);
    range->range_upper_m[i] = 3.0F + static_cast<float>(i);
    range->return_count[i] = static_cast<std::uint8_t>(i % 3);
    for (std::size_t k = 0; k < msgs::Limits::MAX_RETURNS; ++k) {
      range->returns_range_m[k * kN + i] =
          10.0F * static_cast<float>(k + 1) + static_cast<float>(i);
      range->returns_weight[k * kN + i] = -static_cast<float>(k * 100 + i);
    }
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  range->direct[1] = nan;
  range->indirect[2] = -std::numeric_limits<float>::infinity();
  range->range_lower_m[3] = nan;
  range->range_upper_m[4] = std::numeric_limits<float>::infinity();
  range->returns_range_m[kN + 5] = nan;  // return 1, pixel 5
  range->returns_weight[6] = nan;        // return 0, pixel 6

  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  EXPECT_EQ(frame.max_returns, 2U);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_EQ(frame.direct[i], i == 1 ? 0.0F : 1.0F + static_cast<float>(i)) << i;
    EXPECT_EQ(frame.indirect[i], i == 2 ? 0.0F : 0.5F * static_cast<float>(i)) << i;
    EXPECT_EQ(frame.range_lower_m[i], i == 3 ? 0.0F : 2.0F + static_cast<float>(i)) << i;
    EXPECT_EQ(frame.range_upper_m[i], i == 4 ? 0.0F : 3.0F + static_cast<float>(i)) << i;
    EXPECT_EQ(frame.return_count[i], static_cast<float>(i % 3)) << i;
    for (std::uint32_t k = 0; k < 2; ++k) {
      const float expected_range =
          k == 1 && i == 5 ? 0.0F : 10.0F * static_cast<float>(k + 1) + static_cast<float>(i);
      const float expected_weight = k == 0 && i == 6 ? 0.0F : -static_cast<float>(k * 100 + i);
      EXPECT_EQ(frame.return_range_plane(k)[i], expected_range) << k << " " << i;
      EXPECT_EQ(frame.return_weight_plane(k)[i], expected_weight) << k << " " << i;
    }
  }
  EXPECT_EQ(frame.return_range_plane(1).size(), kN);
  // The planes are prefix-packed per return like the RangeFrame: return 1 starts at kN.
  EXPECT_EQ(frame.return_range_plane(1).data(), frame.returns_range_m.data() + kN);
}

TEST(OutputFrame, ClampsMaxReturnsButKeepsTheReturnCount) {
  const auto range = make_range(4, 2, 1, 1);
  range->max_returns = msgs::Limits::MAX_RETURNS + 3;  // more planes than a RangeFrame holds
  range->return_count[0] = 200;
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  EXPECT_EQ(frame.max_returns, msgs::Limits::MAX_RETURNS);
  // return_count is what the method found, not what the planes hold (docs/range.md): kept.
  EXPECT_EQ(frame.return_count[0], 200.0F);
  EXPECT_EQ(frame.return_count[1], 1.0F);

  range->max_returns = 2;
  range->return_count[0] = 3;  // 3 returns found, the first 2 in the planes
  ASSERT_TRUE(frame.copy_range(*range));
  EXPECT_EQ(frame.max_returns, 2U);
  EXPECT_EQ(frame.return_count[0], 3.0F);

  frame.clear();
  EXPECT_EQ(frame.max_returns, 0U);
}

TEST(OutputFrame, GarbageBecomesFiniteZerosAndClampedConfidence) {
  const auto range = make_range(4, 2, 1, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  range->range_m[0] = nan;
  range->range_m[1] = -inf;
  range->amplitude[2] = inf;
  range->confidence[3] = 7.0F;
  range->confidence[4] = nan;
  range->status[5] = 255;
  OutputFrame frame;
  ASSERT_TRUE(frame.copy_range(*range));
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    EXPECT_TRUE(std::isfinite(frame.range_m[i])) << i;
    EXPECT_TRUE(std::isfinite(frame.amplitude[i])) << i;
    EXPECT_GE(frame.confidence[i], 0.0F) << i;
    EXPECT_LE(frame.confidence[i], 1.0F) << i;
  }
  EXPECT_EQ(frame.range_m[0], 0.0F);
  EXPECT_EQ(frame.usable[0], 0);  // status ok but the range was NaN
  EXPECT_EQ(frame.usable[1], 0);
  EXPECT_EQ(frame.amplitude[2], 0.0F);
  EXPECT_EQ(frame.confidence[3], 1.0F);
  EXPECT_EQ(frame.confidence[4], 0.0F);
  EXPECT_EQ(frame.status[5], 255.0F);
  EXPECT_EQ(frame.usable[5], 0);

  const auto cloud = make_cloud(4, 2, 1);
  cloud->x[0] = nan;
  cloud->z[1] = inf;
  cloud->valid[2] = 0;
  cloud->intensity[3] = nan;
  ASSERT_TRUE(frame.copy_cloud(*cloud));
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(frame.x[i], 0.0F) << i;
    EXPECT_EQ(frame.y[i], 0.0F) << i;
    EXPECT_EQ(frame.z[i], 0.0F) << i;
    EXPECT_EQ(frame.cloud_confidence[i], 0.0F) << i;
    EXPECT_EQ(frame.valid[i], 0) << i;
  }
  EXPECT_EQ(frame.intensity[3], 0.0F);
  EXPECT_EQ(frame.valid[3], 1);
  EXPECT_FLOAT_EQ(frame.z[3], 2.003F);
}

TEST(OutputFrame, RefusesSizesBeyondTheLimitsAndMismatchedClouds) {
  OutputFrame frame;
  auto range = make_range(4, 2, 1, 1);
  range->width = msgs::Limits::MAX_WIDTH + 1;
  EXPECT_FALSE(frame.copy_range(*range));
  range->width = 0;
  EXPECT_FALSE(frame.copy_range(*range));
  range->width = 4;
  range->height = msgs::Limits::MAX_HEIGHT + 1;
  EXPECT_FALSE(frame.copy_range(*range));
  EXPECT_FALSE(frame.has_range);
  range->height = 2;
  ASSERT_TRUE(frame.copy_range(*range));
  const auto cloud = make_cloud(2, 4, 1);  // 8 points too, but another shape
  EXPECT_FALSE(frame.copy_cloud(*cloud));
  EXPECT_FALSE(frame.has_cloud);
}

TEST(OutputFormats, ParsesTheCommaList) {
  const OutputFormats f = parse_output_formats("exr,png,pcd");
  EXPECT_TRUE(f.exr && f.png && f.pcd);
  EXPECT_FALSE(f.ply);
  EXPECT_TRUE(f.needs_cloud());
  EXPECT_EQ(f.to_string(), "exr,png,pcd");
  const OutputFormats g = parse_output_formats(" ply , exr,exr");
  EXPECT_EQ(g.to_string(), "exr,ply");
  EXPECT_FALSE(parse_output_formats("png").needs_cloud());
}

TEST(OutputFormats, NamesTheUnknownEntry) {
  try {
    parse_output_formats("exr,jpg");
    FAIL() << "jpg accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'jpg'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exr, png, pcd, ply"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_output_formats(""), std::invalid_argument);
  EXPECT_THROW(parse_output_formats("exr,,png"), std::invalid_argument);
}

}  // namespace
}  // namespace tofpipe::outputs
