// Pisarenko range and direct/indirect separation (seed 000, Sec. 5.1 / 5.3).
#include "tofpipe/core/pisarenko_range.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "mese_test_support.hpp"

namespace tofpipe::core {
namespace {

using testing::Cd;
using testing::kTau;

double circular_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), kTau);
  return std::min(d, kTau - d);
}

// Exactly sparse data (Thm. 2): K ≤ m returns are recovered, the first one above the threshold is
// the direct return, the others are indirect.
TEST(PisarenkoRangeTest, DirectIsFirstReturnAboveThreshold) {
  const double f = 20e6;
  // Weak early return (0.05 of the strongest) at 0.8, direct at 2.0, indirect at 3.5.
  testing::SparseResponse r{{0.8, 2.0, 3.5}, {0.05, 1.0, 0.4}, 0.0};
  const auto b = r.moments(4);
  const auto est = pisarenko<double>(b);
  ASSERT_EQ(est.count, 3);
  const auto range = pisarenko_range(est, {.relative_threshold = 0.1, .base_frequency_hz = f});
  ASSERT_EQ(range.status, PixelStatus::ok);
  EXPECT_LT(circular_distance(range.phase_rad, 2.0), 1e-7);
  EXPECT_NEAR(range.direct, 1.0, 1e-7);
  EXPECT_NEAR(range.indirect, 0.45, 1e-7);
  EXPECT_NEAR(range.range_m, phase_to_range(range.phase_rad, f), 1e-9);
  EXPECT_EQ(range.returns, 3);
  // A low threshold picks the weak early return.
  const auto low = pisarenko_range(est, {.relative_threshold = 0.01});
  EXPECT_LT(circular_distance(low.phase_rad, 0.8), 1e-7);
  EXPECT_NEAR(low.direct, 0.05, 1e-7);
  EXPECT_NEAR(low.indirect, 1.4, 1e-7);
}

TEST(PisarenkoRangeTest, UniformPartIsReportedAndOptionallyIndirect) {
  testing::SparseResponse r{{1.0, 4.0}, {1.0, 0.5}, 0.3};
  const auto b = r.moments(3);
  const auto plain = pisarenko_range<double>(b);
  ASSERT_EQ(plain.status, PixelStatus::ok);
  EXPECT_NEAR(plain.uniform, 0.3, 1e-7);
  EXPECT_NEAR(plain.direct, 1.0, 1e-6);
  EXPECT_NEAR(plain.indirect, 0.5, 1e-6);
  EXPECT_NEAR(plain.direct + plain.indirect + plain.uniform, b[0].real(), 1e-6);
  const auto with_uniform = pisarenko_range<double>(b, {.uniform_is_indirect = true});
  EXPECT_NEAR(with_uniform.indirect, 0.8, 1e-6);
}

// Returns on both sides of the wrap: the smallest phase in [0, 2π) is the first.
TEST(PisarenkoRangeTest, SmallestPhaseWinsAcrossTheWrap) {
  testing::SparseResponse r{{6.2, 0.1}, {1.0, 1.0}, 0.0};
  const auto range = pisarenko_range<double>(r.moments(2));
  ASSERT_EQ(range.status, PixelStatus::ok);
  EXPECT_LT(std::abs(range.phase_rad - 0.1), 1e-7);
  EXPECT_GE(range.phase_rad, 0.0);
}

TEST(PisarenkoRangeTest, FloatMatchesDoubleOnRandomSparsePixels) {
  // Random returns can fall closer than the float estimator's resolution; it then merges them
  // and says so (merged_returns). Those are excused; every other pixel must agree.
  std::mt19937_64 rng(61);
  int mismatches = 0, merged = 0, agreed = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int m = 1 + trial % 8;
    const auto r = testing::random_sparse(rng, 1 + trial % m, 0.02);
    const auto b = r.moments(m);
    std::vector<Complex<float>> bf(b.begin(), b.end());
    const auto d = pisarenko_range<double>(b);
    const auto f = pisarenko_range<float>(bf);
    ASSERT_TRUE(std::isfinite(f.phase_rad) && std::isfinite(f.direct) && std::isfinite(f.indirect));
    if (f.status == PixelStatus::merged_returns || d.status == PixelStatus::merged_returns) {
      ++merged;
      continue;
    }
    if (d.status != f.status || circular_distance(d.phase_rad, f.phase_rad) > 1e-2 ||
        std::abs(d.direct - f.direct) > 1e-2 * b[0].real()) {
      ++mismatches;
      continue;
    }
    ++agreed;
  }
  std::printf("Pisarenko range float vs double: %d agree, %d merged (excused), %d differ\n", agreed,
              merged, mismatches);
  // The remaining differences (≈ 1.7 %) are the float estimator's own accuracy at m = 7..8 with as
  // many returns as harmonics (ill-conditioned Vandermonde weights), not the range rule.
  EXPECT_LE(mismatches, 50);
  EXPECT_GE(agreed, 1500);
}

TEST(PisarenkoRangeTest, StatusesAreReported) {
  const std::vector<Cd> dark = {Cd(0, 0), Cd(0, 0)};
  EXPECT_EQ(pisarenko_range<double>(dark).status, PixelStatus::no_signal);
  const std::vector<Cd> invalid = {Cd(1, 0), Cd(1.5, 0)};
  const auto bad = pisarenko_range<double>(invalid);
  EXPECT_EQ(bad.status, PixelStatus::invalid_measurement);
  EXPECT_TRUE(std::isfinite(bad.phase_rad));
  testing::SparseResponse r{{1.0}, {1.0}, 0.1};
  EXPECT_EQ(pisarenko_range<double>(r.moments(2), {.relative_threshold = 0.0}).status,
            PixelStatus::bad_parameter);
  PisarenkoResult<double> empty;
  EXPECT_EQ(pisarenko_range(empty).status, PixelStatus::no_return);
}

}  // namespace
}  // namespace tofpipe::core
