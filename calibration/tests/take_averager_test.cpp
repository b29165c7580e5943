// Outlier-take rejection and averaging (seed 000 Sec. 6: 5–10 % of takes are outliers from
// synchronisation issues and are discarded before averaging). A glitch is modelled as the sim
// does (sim/sensor_model.hpp): a phase slip of all quads of one take, b_j → b_j·e^{ijθ}.
#include "tofpipe/calibration/take_averager.hpp"

#include <gtest/gtest.h>

#include <random>

#include "synthetic_buckets.hpp"

namespace tofpipe::calibration {
namespace {

using testing::Cd;

constexpr std::uint32_t kW = 16, kH = 12, kM = 3;

// Moments of a smooth synthetic scene (two returns per pixel), slipped by theta [rad at f].
void fill_take(DemodulatedFrame& take, double theta, double noise_sigma, std::mt19937_64& rng) {
  take.allocate(kW, kH, kM);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  const std::size_t n = take.pixel_count();
  for (std::size_t p = 0; p < n; ++p) {
    for (std::uint32_t j = 0; j <= kM; ++j) {
      const Cd b = 1000.0 * std::polar(1.0, j * (0.4 + 0.01 * p + theta)) +
                   400.0 * std::polar(1.0, j * (1.9 + theta));
      take.re[j * n + p] = float(b.real() + noise(rng));
      take.im[j * n + p] = float(b.imag() + noise(rng));
    }
    take.ambient[p] = 100.0f;
  }
}

TEST(TakeAverager, PhaseSlippedTakesAreRejectedAndTheAverageIsTheCleanOne) {
  std::mt19937_64 rng(3);
  std::vector<DemodulatedFrame> takes(10), clean(8);
  const std::vector<double> slips{0, 0, 0.3, 0, 0, 0, -0.05, 0, 0, 0};  // takes 2 and 6 glitch
  for (std::size_t t = 0; t < takes.size(); ++t) fill_take(takes[t], slips[t], 0.0, rng);
  for (auto& c : clean) fill_take(c, 0.0, 0.0, rng);

  TakeAverager averager;
  averager.prepare(kW, kH, kM, {});
  DemodulatedFrame mean, clean_mean;
  mean.allocate(kW, kH, kM);
  clean_mean.allocate(kW, kH, kM);
  TakeRejection rejection, clean_rejection;
  ASSERT_TRUE(averager.average(takes, mean, rejection));
  ASSERT_TRUE(averager.average(clean, clean_mean, clean_rejection));
  EXPECT_EQ(rejection.rejected_count, 2u);
  for (std::size_t t = 0; t < takes.size(); ++t) EXPECT_EQ(rejection.rejected[t], slips[t] != 0);
  EXPECT_EQ(rejection.voting_pixels, kW * kH);
  EXPECT_EQ(clean_rejection.rejected_count, 0u);
  for (std::size_t i = 0; i < mean.re.size(); ++i) {
    EXPECT_NEAR(mean.re[i], clean_mean.re[i], 1e-3f);
    EXPECT_NEAR(mean.im[i], clean_mean.im[i], 1e-3f);
  }
}

// vote / decide / mean over a split of the pixels (the calibration node's row bands: ranges
// that start off the 64-pixel chunks, summed in any order) give the same rejection and the same
// bits as average(), with noise, a glitched take and a saturated pixel.
TEST(TakeAverager, PixelRangesGiveTheSameRejectionAndBitsAsTheWholeFrame) {
  std::mt19937_64 rng(5);
  std::vector<DemodulatedFrame> takes(5);
  for (std::size_t t = 0; t < takes.size(); ++t) fill_take(takes[t], t == 3 ? 0.2 : 0.0, 2.0, rng);
  takes[1].saturated[70] = 1;
  TakeAverager averager;
  averager.prepare(kW, kH, kM, {});
  DemodulatedFrame whole, split;
  whole.allocate(kW, kH, kM);
  split.allocate(kW, kH, kM);
  TakeRejection expected, rejection;
  ASSERT_TRUE(averager.average(takes, whole, expected));
  const std::size_t n = std::size_t(kW) * kH;
  const std::vector<std::pair<std::size_t, std::size_t>> ranges{
      {100, 101}, {0, 37}, {101, n}, {37, 100}};
  TakeAverager::Votes votes;
  for (const auto& [first, last] : ranges) {
    TakeAverager::Votes band;
    averager.vote(takes, first, last, band);
    votes.voting += band.voting;
    for (std::size_t t = 0; t < kMaxTakes; ++t) votes.outlier[t] += band.outlier[t];
  }
  averager.decide(std::uint32_t(takes.size()), votes, rejection);
  for (const auto& [first, last] : ranges) averager.mean(takes, rejection, split, first, last);
  EXPECT_EQ(rejection.rejected_count, 1u);
  EXPECT_TRUE(rejection.rejected[3]);
  EXPECT_EQ(rejection.voting_pixels, n - 1);  // the saturated pixel does not vote
  EXPECT_EQ(rejection.rejected, expected.rejected);
  EXPECT_EQ(rejection.outlier_vote_fraction, expected.outlier_vote_fraction);
  EXPECT_EQ(rejection.voting_pixels, expected.voting_pixels);
  EXPECT_EQ(split.re, whole.re);
  EXPECT_EQ(split.im, whole.im);
  EXPECT_EQ(split.ambient, whole.ambient);
  EXPECT_EQ(split.saturated, whole.saturated);
}

TEST(TakeAverager, NoisyTakesKeepEveryCleanTakeAndFindTheGlitch) {
  // Noise σ = 5 on |b| ≈ 1400: a 0.1 rad slip moves b_1 by ~140, b_3 by ~400 (≫ noise).
  for (std::uint64_t trial = 0; trial < 20; ++trial) {
    std::mt19937_64 rng(100 + trial);
    const std::uint32_t count = 3 + std::uint32_t(trial % 8);
    const std::uint32_t glitch = std::uint32_t(trial) % count;
    std::vector<DemodulatedFrame> takes(count);
    for (std::uint32_t t = 0; t < count; ++t)
      fill_take(takes[t], t == glitch ? 0.1 : 0.0, 5.0, rng);
    TakeAverager averager;
    averager.prepare(kW, kH, kM, {});
    DemodulatedFrame mean;
    mean.allocate(kW, kH, kM);
    TakeRejection rejection;
    ASSERT_TRUE(averager.average(takes, mean, rejection));
    EXPECT_EQ(rejection.rejected_count, 1u) << "trial " << trial;
    EXPECT_TRUE(rejection.rejected[glitch]) << "trial " << trial;
    for (std::uint32_t t = 0; t < count; ++t)
      if (t != glitch) {
        EXPECT_LT(rejection.outlier_vote_fraction[t], 0.1f) << "trial " << trial;
      }
  }
}

TEST(TakeAverager, TwoTakesCannotBeToldApartAndAreAveraged) {
  std::mt19937_64 rng(5);
  std::vector<DemodulatedFrame> takes(2);
  fill_take(takes[0], 0.0, 0.0, rng);
  fill_take(takes[1], 0.5, 0.0, rng);
  TakeAverager averager;
  averager.prepare(kW, kH, kM, {});
  DemodulatedFrame mean;
  mean.allocate(kW, kH, kM);
  TakeRejection rejection;
  ASSERT_TRUE(averager.average(takes, mean, rejection));
  EXPECT_EQ(rejection.rejected_count, 0u);
  for (std::size_t i = 0; i < mean.re.size(); ++i)
    EXPECT_NEAR(mean.re[i], 0.5f * (takes[0].re[i] + takes[1].re[i]), 1e-3f);
}

TEST(TakeAverager, SaturatedAndDarkPixelsDoNotVote) {
  std::mt19937_64 rng(9);
  std::vector<DemodulatedFrame> takes(5);
  for (std::uint32_t t = 0; t < 5; ++t) fill_take(takes[t], t == 1 ? 0.2 : 0.0, 0.0, rng);
  for (std::size_t p = 0; p < 10; ++p) takes[3].saturated[p] = 1;
  TakeAverager averager;
  averager.prepare(kW, kH, kM, {.min_signal = 0.0f});
  DemodulatedFrame mean;
  mean.allocate(kW, kH, kM);
  TakeRejection rejection;
  ASSERT_TRUE(averager.average(takes, mean, rejection));
  EXPECT_EQ(rejection.voting_pixels, kW * kH - 10);
  EXPECT_TRUE(rejection.rejected[1]);
  EXPECT_EQ(mean.saturated[0], 1);  // a kept take was saturated there
  // Everything dark: nobody votes, nothing is rejected.
  averager.prepare(kW, kH, kM, {.min_signal = 1e6f});
  ASSERT_TRUE(averager.average(takes, mean, rejection));
  EXPECT_EQ(rejection.voting_pixels, 0u);
  EXPECT_EQ(rejection.rejected_count, 0u);
}

TEST(TakeAverager, BadParametersAndSizes) {
  TakeAverager averager;
  EXPECT_THROW(averager.prepare(kW, kH, kM, {.outlier_threshold = 1.0f}), std::invalid_argument);
  EXPECT_THROW(averager.prepare(kW, kH, kM, {.outlier_pixel_fraction = 1.0f}),
               std::invalid_argument);
  EXPECT_THROW(averager.prepare(kW, kH, 0, {}), std::invalid_argument);
  averager.prepare(kW, kH, kM, {});
  std::vector<DemodulatedFrame> takes(1);
  takes[0].allocate(kW, kH + 1, kM);
  DemodulatedFrame mean;
  mean.allocate(kW, kH, kM);
  TakeRejection rejection;
  EXPECT_FALSE(averager.average(takes, mean, rejection));
  EXPECT_FALSE(averager.average({}, mean, rejection));
}

}  // namespace
}  // namespace tofpipe::calibration
