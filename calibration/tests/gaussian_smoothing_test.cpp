// Masked separable Gaussian smoothing (σ default 0.6 px): the kernel is the normalised sampled
// Gaussian, a constant field is unchanged (also at borders and around masked pixels), a linear
// ramp is unchanged inside (symmetric kernel), invalid pixels neither contribute nor change.
#include "tofpipe/calibration/gaussian_smoothing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

namespace tofpipe::calibration {
namespace {

TEST(GaussianSmoothing, KernelOfSigma06SumsToOneAndIsTheSampledGaussian) {
  GaussianSmoother s;
  s.prepare(8, 8, 0.6f);
  ASSERT_EQ(s.radius(), 2);  // ⌈3σ⌉
  const auto k = s.kernel();
  ASSERT_EQ(k.size(), 5u);
  EXPECT_NEAR(std::accumulate(k.begin(), k.end(), 0.0), 1.0, 1e-6);
  // g_k ∝ exp(−k²/(2·0.36)): 1, 0.249352, 0.003866 → normalised by 1.506436.
  const double norm = 1 + 2 * std::exp(-1 / 0.72) + 2 * std::exp(-4 / 0.72);
  EXPECT_NEAR(k[2], 1 / norm, 1e-7);
  EXPECT_NEAR(k[1], std::exp(-1 / 0.72) / norm, 1e-7);
  EXPECT_NEAR(k[0], std::exp(-4 / 0.72) / norm, 1e-7);
  EXPECT_EQ(k[0], k[4]);
  EXPECT_EQ(k[1], k[3]);
}

TEST(GaussianSmoothing, ConstantFieldIsIdentityEverywhere) {
  for (float sigma : {0.6f, 1.5f, 4.0f}) {
    GaussianSmoother s;
    s.prepare(13, 9, sigma);
    std::vector<std::uint8_t> mask(13 * 9, 1);
    mask[0] = mask[20] = mask[21] = mask[60] = 0;  // holes
    ASSERT_TRUE(s.set_mask(mask));
    std::vector<float> plane(13 * 9, 3.75f);
    ASSERT_TRUE(s.smooth(plane));
    for (float v : plane) EXPECT_NEAR(v, 3.75f, 3.75f * 1e-6f) << "sigma " << sigma;
  }
}

TEST(GaussianSmoothing, LinearRampIsKeptInsideAndImpulseSpreadsAsTheKernel) {
  GaussianSmoother s;
  s.prepare(20, 20, 0.6f);
  std::vector<std::uint8_t> mask(400, 1);
  s.set_mask(mask);
  std::vector<float> ramp(400);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) ramp[y * 20 + x] = 2.0f * x - 0.5f * y;
  auto smoothed = ramp;
  s.smooth(smoothed);
  for (int y = 2; y < 18; ++y)
    for (int x = 2; x < 18; ++x) EXPECT_NEAR(smoothed[y * 20 + x], ramp[y * 20 + x], 1e-4f);

  std::vector<float> impulse(400, 0.0f);
  impulse[10 * 20 + 10] = 1.0f;
  s.smooth(impulse);
  const auto k = s.kernel();
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx)
      EXPECT_NEAR(impulse[(10 + dy) * 20 + 10 + dx], k[dy + 2] * k[dx + 2], 1e-7f);
}

TEST(GaussianSmoothing, InvalidPixelsNeitherContributeNorChange) {
  GaussianSmoother s;
  s.prepare(7, 7, 0.6f);
  std::vector<std::uint8_t> mask(49, 1);
  mask[24] = 0;  // centre invalid and holding NaN
  s.set_mask(mask);
  std::vector<float> plane(49, 1.0f);
  plane[24] = std::numeric_limits<float>::quiet_NaN();
  s.smooth(plane);
  EXPECT_TRUE(std::isnan(plane[24]));  // untouched
  for (int p = 0; p < 49; ++p)
    if (p != 24) {
      EXPECT_NEAR(plane[p], 1.0f, 1e-6f) << p;
    }
}

// The banded passes (the calibration node's row bands): for 1..5 bands, rows split as BandPool
// splits them, the passes of all bands then the second passes give the same bits as set_mask +
// smooth on the whole plane — also for wide kernels whose halo spans more than one band — and
// leave invalid pixels (NaN here) as they were.
TEST(GaussianSmoothing, RowBandsGiveTheSameBitsAsTheWholePlane) {
  constexpr std::uint32_t w = 23, h = 17;
  std::vector<std::uint8_t> mask(w * h, 1);
  mask[5] = mask[3 * w + 7] = mask[8 * w] = mask[8 * w + 1] = mask[w * h - 1] = 0;
  std::vector<float> a(w * h), b(w * h);
  for (std::uint32_t p = 0; p < w * h; ++p) {
    a[p] = std::sin(0.37f * float(p)) * 100.0f + float(p % w);
    b[p] = std::cos(0.11f * float(p)) * 10.0f - float(p / w);
  }
  a[3 * w + 7] = b[8 * w] = std::numeric_limits<float>::quiet_NaN();  // invalid: anything
  for (float sigma : {0.6f, 2.0f}) {
    GaussianSmoother whole;
    whole.prepare(w, h, sigma);
    ASSERT_TRUE(whole.set_mask(mask));
    auto ra = a, rb = b;
    ASSERT_TRUE(whole.smooth(ra));
    ASSERT_TRUE(whole.smooth(rb));
    for (std::uint32_t bands = 1; bands <= 5; ++bands) {
      GaussianSmoother s;
      s.prepare(w, h, sigma, 2, bands);
      auto pa = a, pb = b;
      const auto row = [&](std::uint32_t band) { return std::uint32_t(h * band / bands); };
      for (std::uint32_t band = 0; band < bands; ++band) {
        s.mask_rows(mask.data(), row(band), row(band + 1));
        s.plane_rows(0, pa.data(), row(band), row(band + 1), band);
        s.plane_rows(1, pb.data(), row(band), row(band + 1), band);
      }
      for (std::uint32_t band = bands; band-- > 0;) {  // in reverse: no band order assumed
        s.normaliser_rows(row(band), row(band + 1));
        s.finish_rows(0, pa.data(), row(band), row(band + 1), band);
        s.finish_rows(1, pb.data(), row(band), row(band + 1), band);
      }
      EXPECT_EQ(std::memcmp(pa.data(), ra.data(), pa.size() * 4), 0) << sigma << " " << bands;
      EXPECT_EQ(std::memcmp(pb.data(), rb.data(), pb.size() * 4), 0) << sigma << " " << bands;
      EXPECT_TRUE(std::isnan(pa[3 * w + 7]) && std::isnan(pb[8 * w]));
    }
  }
}

TEST(GaussianSmoothing, BadSigmaAndSizes) {
  GaussianSmoother s;
  EXPECT_THROW(s.prepare(8, 8, 0.0f), std::invalid_argument);
  EXPECT_THROW(s.prepare(8, 8, std::numeric_limits<float>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(s.prepare(0, 8, 1.0f), std::invalid_argument);
  EXPECT_THROW(s.prepare(8, 8, 1.0f, 0, 1), std::invalid_argument);
  EXPECT_THROW(s.prepare(8, 8, 1.0f, 1, 0), std::invalid_argument);
  s.prepare(8, 8, 1.0f);
  std::vector<std::uint8_t> mask(10, 1);
  EXPECT_FALSE(s.set_mask(mask));
  std::vector<float> plane(10);
  EXPECT_FALSE(s.smooth(plane));
}

}  // namespace
}  // namespace tofpipe::calibration
