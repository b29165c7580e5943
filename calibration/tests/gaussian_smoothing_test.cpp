// Masked separable Gaussian smoothing (σ default 0.6 px): the kernel is the normalised sampled
// Gaussian, a constant field is unchanged (also at borders and around masked pixels), a linear
// ramp is unchanged inside (symmetric kernel), invalid pixels neither contribute nor change.
#include "tofpipe/calibration/gaussian_smoothing.hpp"

#include <gtest/gtest.h>

#include <cmath>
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

TEST(GaussianSmoothing, BadSigmaAndSizes) {
  GaussianSmoother s;
  EXPECT_THROW(s.prepare(8, 8, 0.0f), std::invalid_argument);
  EXPECT_THROW(s.prepare(8, 8, std::numeric_limits<float>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(s.prepare(0, 8, 1.0f), std::invalid_argument);
  s.prepare(8, 8, 1.0f);
  std::vector<std::uint8_t> mask(10, 1);
  EXPECT_FALSE(s.set_mask(mask));
  std::vector<float> plane(10);
  EXPECT_FALSE(s.smooth(plane));
}

}  // namespace
}  // namespace tofpipe::calibration
