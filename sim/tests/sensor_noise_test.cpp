// Noise and signal-limit tests of the sensor model (docs/sim-sensor-model.md "Noise"):
//   * photon shot noise is Poisson in electrons: mean and variance at 3, 20, 50, 1000 e (z-tests
//     |z| < 4 with a fixed seed; for Poisson Var(s²) ≈ (μ + 2μ²)/N), the pmf at 3 e by χ²;
//   * read noise adds σ_r² to the variance (plus the 1/12 DN² of rounding at 1 e/DN);
//   * saturation reads exactly saturation_level(); ADC rounding and clipping;
//   * determinism: output is a pure function of (seed, camera, frame index); expose() does not
//     allocate.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "../../core/tests/allocation_counter.hpp"
#include "../src/noise.hpp"
#include "tofpipe/sim/sensor_model.hpp"

namespace tofpipe::sim {
namespace {

constexpr std::uint32_t kWidth = 64, kHeight = 64;
constexpr double kExposure = 1e-3;

/// A camera whose every pixel reads `mean` electrons of ambient light (sine gate: S_0 = ½), no
/// lights; 1 e/DN, black level 100, 16 bits, no FPN.
Scene flat_scene(double mean, double read_noise = 0, bool shot = true) {
  Scene scene;
  CameraSpec cam;
  cam.width = kWidth;
  cam.height = kHeight;
  SensorSpec& s = cam.sensor;
  s.light_waveform = {WaveformShape::sine, 1, 0.5};
  s.sensor_waveform = {WaveformShape::sine, 1, 0.5};
  s.ambient_electrons_per_s = mean / (kExposure * 0.5);
  s.full_well_electrons = 1e7;
  s.conversion_gain_e_per_dn = 1;
  s.read_noise_electrons = read_noise;
  s.black_level_dn = 100;
  s.adc_bits = 16;
  s.shot_noise = shot;
  s.fpn_phase_rad = 0;
  s.fpn_amplitude = 0;
  scene.cameras.push_back(cam);
  return scene;
}

TransientImage empty_image(std::uint32_t w = kWidth, std::uint32_t h = kHeight) {
  TransientImage image;
  image.resize(w, h);
  return image;
}

std::vector<QuadDrive> two_quads() {
  std::vector<QuadDrive> quads(2);
  for (auto& q : quads) {
    q.sensor.sensor_frequency_hz = 20e6;
    q.sensor.exposure_s = float(kExposure);
  }
  quads[1].sensor.phase_rad = std::numbers::pi;
  return quads;
}

/// All samples (DN − black) of `frames` takes of both quads.
std::vector<double> samples(const Scene& scene, int frames) {
  SensorModel model(scene, 0);
  const auto quads = two_quads();
  model.precompute(empty_image(), quads);
  std::vector<std::uint16_t> dn(2 * kWidth * kHeight);
  std::vector<double> out;
  for (int f = 0; f < frames; ++f) {
    model.expose(std::uint64_t(f), quads, dn);
    for (std::uint16_t v : dn) out.push_back(double(v) - scene.cameras[0].sensor.black_level_dn);
  }
  return out;
}

struct Moments {
  double mean, variance, kurtosis;
};
Moments moments(const std::vector<double>& x) {
  double m = 0;
  for (double v : x) m += v;
  m /= double(x.size());
  double m2 = 0, m4 = 0;
  for (double v : x) {
    const double d = (v - m) * (v - m);
    m2 += d;
    m4 += d * d;
  }
  m2 /= double(x.size() - 1);
  m4 /= double(x.size());
  return {m, m2, m4 / (m2 * m2)};
}

// The Ziggurat normal (Marsaglia & Tsang 2000) behind read noise and the Poisson normal regime:
// moments and two-sided tail probabilities P(|z| > k) = erfc(k/√2) for k = 1..4, 4e6 draws,
// |z-score| < 4 each.
TEST(SensorNoise, ZigguratNormalHasGaussianMomentsAndTails) {
  detail::Xoshiro256pp rng(detail::hash_key({7, 0, 1}));
  const long n = 4'000'000;
  double sum = 0, sum2 = 0, sum4 = 0;
  std::array<long, 5> beyond{};
  for (long i = 0; i < n; ++i) {
    const double z = detail::standard_normal(rng);
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
    for (int k = 1; k <= 4; ++k) beyond[k] += std::fabs(z) > k ? 1 : 0;
  }
  const double dn = double(n);
  EXPECT_LT(std::fabs(sum / dn) / std::sqrt(1 / dn), 4.0);
  EXPECT_LT(std::fabs(sum2 / dn - 1) / std::sqrt(2 / dn), 4.0);
  EXPECT_LT(std::fabs(sum4 / dn - 3) / std::sqrt(96 / dn), 4.0);  // Var z⁴ = 105 − 9
  for (int k = 1; k <= 4; ++k) {
    const double p = std::erfc(k / std::sqrt(2.0));
    EXPECT_LT(std::fabs(double(beyond[k]) / dn - p) / std::sqrt(p * (1 - p) / dn), 4.0) << k;
  }
}

// Shot noise: exact inversion below 30 e, continuity-corrected normal (σ² = μ − 1/12) above.
TEST(SensorNoise, ShotNoiseMeanAndVarianceArePoisson) {
  for (double mu : {3.0, 20.0, 50.0, 1000.0}) {
    const auto x = samples(flat_scene(mu), 25);  // 204 800 samples
    const double n = double(x.size());
    const Moments m = moments(x);
    EXPECT_LT(std::fabs(m.mean - mu) / std::sqrt(mu / n), 4.0) << mu << ": mean " << m.mean;
    EXPECT_LT(std::fabs(m.variance - mu) / std::sqrt((mu + 2 * mu * mu) / n), 4.0)
        << mu << ": variance " << m.variance;
    for (double v : x) ASSERT_EQ(v, std::floor(v));  // whole electrons at 1 e/DN
    if (mu == 1000.0) {
      EXPECT_NEAR(m.kurtosis, 3.0, 0.05);  // Gaussian-like, 3 + 1/μ
    }
  }
}

// The pmf at μ = 3 e: χ² over k = 0..9 and k ≥ 10 (10 degrees of freedom; 29.6 is the 0.1 %
// critical value).
TEST(SensorNoise, ShotNoiseDistributionAtThreeElectrons) {
  const double mu = 3.0;
  const auto x = samples(flat_scene(mu), 25);
  std::vector<double> observed(11, 0.0);
  for (double v : x) observed[std::min<std::size_t>(std::size_t(v), 10)] += 1;
  double p = std::exp(-mu), cdf = 0, chi2 = 0;
  for (int k = 0; k <= 10; ++k) {
    const double prob = k < 10 ? p : 1.0 - cdf;
    const double expected = prob * double(x.size());
    chi2 += (observed[k] - expected) * (observed[k] - expected) / expected;
    cdf += p;
    p *= mu / (k + 1);
  }
  EXPECT_LT(chi2, 29.6);
}

// Read noise is Gaussian and adds σ_r² (σ_r = 6 e); the DN rounding adds 1/12.
TEST(SensorNoise, ReadNoiseAddsItsVariance) {
  const auto with = samples(flat_scene(1000, 6.0), 25);
  const double n = double(with.size());
  const Moments m = moments(with);
  const double expected = 1000 + 36 + 1.0 / 12;
  EXPECT_LT(std::fabs(m.variance - expected) / (expected * std::sqrt(2 / n)), 4.0) << m.variance;
  EXPECT_LT(std::fabs(m.mean - 1000) / std::sqrt(expected / n), 4.0) << m.mean;
  // Read noise alone (shot noise off): σ² = 36 + 1/12, mean exact.
  const Moments r = moments(samples(flat_scene(500, 6.0, false), 10));
  EXPECT_NEAR(r.variance, 36 + 1.0 / 12, 4 * 36 * std::sqrt(2.0 / (10 * 2 * 4096)));
  EXPECT_NEAR(r.mean, 500, 4 * 6 / std::sqrt(10 * 2 * 4096.0));
}

/// Per-pixel unmodulated light: pixel p gets weight p·step, so μ_p = T k S_0 L_0 · w_p.
struct RampSetup {
  Scene scene;
  TransientImage image;
  std::vector<QuadDrive> quads;
  std::vector<double> mu;
};
RampSetup ramp(double max_electrons, double full_well, std::uint32_t bits, double black,
               double gain) {
  RampSetup r;
  r.scene = flat_scene(0, 0, false);
  auto& s = r.scene.cameras[0].sensor;
  s.full_well_electrons = full_well;
  s.adc_bits = bits;
  s.black_level_dn = black;
  s.conversion_gain_e_per_dn = gain;
  s.ambient_electrons_per_s = 0;
  LightSpec light;
  light.device = 0;
  r.scene.lights.push_back(light);
  r.image = empty_image();
  const std::size_t n = r.image.pixel_count();
  const double per_weight = kExposure * s.electrons_per_unit_per_s * 0.25;  // T k S_0 L_0
  for (std::size_t p = 0; p < n; ++p) {
    r.image.return_begin[p] = std::uint32_t(p);
    PathReturn ret;
    ret.path_length_m = 3;
    ret.weight = float(max_electrons * double(p) / double(n) / per_weight);
    r.image.returns.push_back(ret);
    r.mu.push_back(double(ret.weight) * per_weight);
  }
  r.image.return_begin[n] = std::uint32_t(n);
  QuadDrive q;
  q.sensor.sensor_frequency_hz = 20e6;
  q.sensor.exposure_s = float(kExposure);
  q.lights[0].on = true;  // constant light (frequency 0) at its mean a·L_0
  r.quads = {q};
  return r;
}

// Full well: photo-electrons ≥ full well read exactly saturation_level() (2^12 − 1 = 4095) even
// though full_well/gain + black = 4064 is below it; otherwise DN = ⌊e/gain + black + ½⌋.
TEST(SensorNoise, SaturationAndAdcQuantisation) {
  RampSetup r = ramp(40000, 20000, 12, 64, 5);
  SensorModel model(r.scene, 0);
  EXPECT_EQ(model.saturation_level(), 4095);
  model.precompute(r.image, r.quads);
  std::vector<std::uint16_t> dn(kWidth * kHeight);
  ExposureInfo info;
  model.expose(0, r.quads, dn, &info);
  std::uint32_t saturated = 0;
  for (std::size_t p = 0; p < dn.size(); ++p) {
    if (r.mu[p] >= 20000) {
      ++saturated;
      EXPECT_EQ(dn[p], 4095) << p;
    } else {
      EXPECT_EQ(dn[p], std::uint16_t(std::floor(r.mu[p] / 5 + 64 + 0.5))) << p;
      EXPECT_NEAR(model.expected_dn(0, p), r.mu[p] / 5 + 64, 1e-9 * (r.mu[p] / 5 + 64));
    }
  }
  EXPECT_EQ(info.saturated_pixels, saturated);
  EXPECT_GT(saturated, 1000u);
  // ADC clip: a deep well but 10 bits (1023 DN): e/gain + black ≥ 1023 reads 1023, counted.
  RampSetup adc = ramp(40000, 1e6, 10, 64, 5);
  SensorModel ten_bit(adc.scene, 0);
  ten_bit.precompute(adc.image, adc.quads);
  ten_bit.expose(0, adc.quads, dn, &info);
  std::uint32_t clipped = 0;
  for (std::size_t p = 0; p < dn.size(); ++p) {
    const double expected = std::floor(adc.mu[p] / 5 + 64 + 0.5);
    clipped += expected >= 1023 ? 1 : 0;
    EXPECT_EQ(dn[p], std::uint16_t(std::min(expected, 1023.0))) << p;
  }
  EXPECT_EQ(info.saturated_pixels, clipped);
  EXPECT_GT(clipped, 1000u);
  // Below zero: read noise around a black level of 0 clips at 0 DN (no wrap-around).
  Scene dark = flat_scene(0, 6.0, false);
  dark.cameras[0].sensor.black_level_dn = 0;
  SensorModel dark_model(dark, 0);
  const auto quads = two_quads();
  dark_model.precompute(empty_image(), quads);
  std::vector<std::uint16_t> dark_dn(2 * kWidth * kHeight);
  dark_model.expose(0, quads, dark_dn);
  std::size_t zeros = 0;
  for (std::uint16_t v : dark_dn) {
    EXPECT_LT(v, 40);
    zeros += v == 0 ? 1 : 0;
  }
  EXPECT_NEAR(double(zeros) / double(dark_dn.size()),
              0.5 + 0.5 * std::erf(0.5 / (6 * std::sqrt(2.0))), 0.03);
}

// Absurdly bright returns (1e12 a.u., ~1e12 times the full well) read saturation_level() on the
// mean path and on the rotating path (thermal drift), never a NaN cast or a dark pixel; weights
// beyond 1e12 a.u. or non-finite are rejected by precompute.
TEST(SensorNoise, AbsurdWeightsReadSaturated) {
  for (double drift : {0.0, 1e-3}) {
    RampSetup r = ramp(1000, 20000, 12, 64, 5);
    r.scene.cameras[0].sensor.thermal_drift_rad_per_s = drift;
    r.scene.cameras[0].sensor.shot_noise = true;
    r.scene.cameras[0].sensor.read_noise_electrons = 6;
    r.image.returns[5].weight = 1e12f;
    r.quads[0].lights[0].frequency_hz = 20e6;  // modulated: AC fields exist
    r.quads[0].start_s = 10;
    SensorModel model(r.scene, 0);
    model.precompute(r.image, r.quads);
    std::vector<std::uint16_t> dn(kWidth * kHeight);
    ExposureInfo info;
    model.expose(0, r.quads, dn, &info);
    EXPECT_EQ(dn[5], 4095) << drift;
    EXPECT_EQ(info.saturated_pixels, 1u) << drift;
    r.image.returns[5].weight = 1e13f;
    EXPECT_THROW(model.precompute(r.image, r.quads), std::invalid_argument);
    r.image.returns[5].weight = NAN;
    EXPECT_THROW(model.precompute(r.image, r.quads), std::invalid_argument);
  }
}

// Same (seed, camera, frame) → identical images; another frame or seed → different noise.
TEST(SensorNoise, DeterministicPerSeedAndFrame) {
  Scene scene = flat_scene(200, 6.0);
  scene.cameras[0].sensor.fpn_amplitude = 0.03;
  const auto quads = two_quads();
  auto take = [&](const Scene& s, std::uint64_t frame, unsigned threads = 1) {
    SensorModel model(s, 0);
    model.set_thread_count(threads);
    EXPECT_EQ(model.thread_count(), threads);
    model.precompute(empty_image(), quads);
    std::vector<std::uint16_t> dn(2 * kWidth * kHeight);
    model.expose(frame, quads, dn);
    return dn;
  };
  const auto a = take(scene, 17);
  EXPECT_EQ(a, take(scene, 17));
  EXPECT_EQ(a, take(scene, 17, 2));  // rows split over a pool: the same bytes
  EXPECT_EQ(a, take(scene, 17, 5));
  const auto b = take(scene, 18);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i] ? 1 : 0;
  EXPECT_GT(differ, a.size() / 2);
  Scene reseeded = scene;
  reseeded.render.seed = 99;
  EXPECT_NE(a, take(reseeded, 17));
  // The two quads of one take are independent draws (not one noise image twice).
  std::size_t same = 0;
  for (std::size_t i = 0; i < kWidth * kHeight; ++i) same += a[i] == a[i + kWidth * kHeight];
  EXPECT_LT(same, kWidth * kHeight / 10);
}

// expose() is noexcept and allocation-free (also on the rotating path: drift, glitch, beats).
TEST(SensorNoise, ExposeDoesNotAllocate) {
  Scene scene = flat_scene(200, 6.0);
  scene.cameras[0].sensor.thermal_drift_rad_per_s = 1e-3;
  scene.cameras[0].sensor.outlier_probability = 0.5;
  scene.cameras[0].sensor.light_waveform = {WaveformShape::square, 15, 0.5};
  scene.cameras[0].sensor.sensor_waveform = {WaveformShape::square, 15, 0.5};
  LightSpec light;
  light.device = 0;
  scene.lights.push_back(light);
  TransientImage image = empty_image();
  for (std::size_t p = 0; p < image.pixel_count(); ++p) {
    image.return_begin[p] = std::uint32_t(p);
    PathReturn r;
    r.path_length_m = 4;
    r.weight = 0.01f;
    image.returns.push_back(r);
  }
  image.return_begin.back() = std::uint32_t(image.pixel_count());
  auto quads = two_quads();
  for (auto& q : quads) {
    q.lights[0].on = true;
    q.lights[0].frequency_hz = 20e6;
    q.sensor.phase_scheme = 2;
    q.sensor.phase_steps = 8;
  }
  SensorModel model(scene, 0);
  model.set_thread_count(2);  // also through the worker pool
  model.precompute(image, quads);
  std::vector<std::uint16_t> dn(2 * kWidth * kHeight);
  ExposureInfo info;
  static_assert(noexcept(model.expose(0, quads, dn, &info)));
  g_allocations = 0;
  g_count_allocations = true;
  for (std::uint64_t f = 0; f < 5; ++f) {
    for (auto& q : quads) q.start_s = 10.0 * double(f);
    model.expose(f, quads, dn, &info);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(info.valid);
}

}  // namespace
}  // namespace tofpipe::sim
