// Dense path-length cubes from analytic transients (transient_binning.hpp): a Dirac lands in the
// bin that contains it, an EMG's bins sum to its weight and its mean is μ + decay (the mean of
// Gaussian ∗ exponential; seed 000 Fig. 11b model), continuous bins keep their mass when
// re-binned, and other devices' light is left out.
#include "tofpipe/sim/transient_binning.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace tofpipe::sim {
namespace {

Scene two_light_scene() {
  Scene s;
  s.cameras.resize(2);
  s.lights.push_back(LightSpec{.name = "own", .device = 0});
  s.lights.push_back(LightSpec{.name = "other", .device = 1});
  return s;
}

TEST(TransientBinning, EmgCdfLimits) {
  EXPECT_EQ(emg_cdf(0.99, 1.0, 0.0, 0.0), 0.0);
  EXPECT_EQ(emg_cdf(1.0, 1.0, 0.0, 0.0), 1.0);
  EXPECT_NEAR(emg_cdf(1.0, 1.0, 0.1, 0.0), 0.5, 1e-12);                        // Gaussian median
  EXPECT_NEAR(emg_cdf(1.0 + 0.2 * std::log(2.0), 1.0, 0.0, 0.2), 0.5, 1e-12);  // exponential
  EXPECT_NEAR(emg_cdf(100.0, 1.0, 0.05, 0.3), 1.0, 1e-12);
  EXPECT_NEAR(emg_cdf(-100.0, 1.0, 0.05, 0.3), 0.0, 1e-12);
  // Huge λσ (decay ≪ σ): no overflow, tends to the Gaussian shifted by the decay.
  EXPECT_NEAR(emg_cdf(1.0, 1.0, 0.5, 1e-6), 0.5, 1e-5);
}

TEST(TransientBinning, DiracsEmgsAndBinsKeepTheirMassAndPlace) {
  const Scene scene = two_light_scene();
  TransientImage image;
  image.resize(2, 1);
  image.returns = {
      {.path_length_m = 5.013F, .weight = 2.0F, .light = 0},
      {.path_length_m = 6.0F,
       .weight = 1.0F,
       .sigma_m = 0.03F,
       .decay_m = 0.1F,
       .light = 0,
       .kind = ReturnKind::emg},
      {.path_length_m = 5.5F, .weight = 9.0F, .light = 1},  // the other camera's light
  };
  image.return_begin = {0, 3, 3};
  image.bin_start_m = 4.0;
  image.bin_width_m = 0.05;
  image.bin_count = 4;
  image.bin_lights = {0};
  image.bins = {0, 0, 0, 0, 1.0F, 0.5F, 0, 0};  // pixel 1: 1.0 in [4.0, 4.05), 0.5 in [4.05, 4.1)
  const BinnedTransient out = bin_transient(image, scene, 0, 0.02);
  EXPECT_EQ(out.bin_width_m, 0.02);
  EXPECT_NEAR(out.start_m, 4.0, 1e-12);
  ASSERT_EQ(out.cube.width, 2U);
  const std::uint32_t bins = out.cube.bins;
  const float* p0 = out.cube.values.data();
  const float* p1 = p0 + bins;
  // Dirac at 5.013 m: bin floor((5.013 − 4)/0.02) = 50.
  EXPECT_FLOAT_EQ(p0[50], 2.0F);
  double emg_mass = 0, emg_mean = 0;
  for (std::uint32_t t = 0; t < bins; ++t) {
    if (t == 50) continue;
    emg_mass += p0[t];
    emg_mean += p0[t] * (out.start_m + (t + 0.5) * 0.02);
  }
  EXPECT_NEAR(emg_mass, 1.0, 1e-5)
      << "(tail cut at 12 decays: e^-12 = 6e-6) the other device's 9.0 must not be in the cube";
  EXPECT_NEAR(emg_mean / emg_mass, 6.0 + 0.1, 2e-3);
  double bin_mass = 0;
  for (std::uint32_t t = 0; t < bins; ++t) bin_mass += p1[t];
  EXPECT_NEAR(bin_mass, 1.5, 1e-6);
  EXPECT_NEAR(p1[0] + p1[1], 1.0 * 0.04 / 0.05, 1e-6);  // [4.0, 4.04) of the first source bin
}

}  // namespace
}  // namespace tofpipe::sim
