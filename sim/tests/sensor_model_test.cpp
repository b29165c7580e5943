// Signal tests of the sensor model (sim/include/tofpipe/sim/sensor_model.hpp,
// docs/sim-sensor-model.md). Every transient is built by hand (Diracs, EMGs, bins per pixel).
//   * four-bucket demodulation of sinusoids gives the analytic b_j = K·H(j f) (core conventions:
//     b_j = ∫h e^{+ijφ}, baselines.hpp: b = (i0 − i180) + i(i270 − i90); seed 002 Eqs. 3–5);
//   * arccos-phase sampling (seed 000 Eq. 3, Fig. 3) and harmonic cancellation (seed 000 Sec. 4.1,
//     Payne et al. 2010) suppress harmonics;
//   * heterodyne / homodyne ratio = the exact finite-exposure form (seed 002 Eqs. 6–8,
//     core/doppler.hpp);
//   * multi-device beats at equal frequencies, none at different ones (seed 002 Eqs. 9–10, Fig. 6);
//   * fixed pattern, thermal drift, outlier takes (seed 000 Sec. 6); determinism; validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <filesystem>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/doppler.hpp"
#include "tofpipe/msgs/capture_plan.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/renderer.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/sensor_model.hpp"

namespace tofpipe::sim {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
constexpr double kC = core::kSpeedOfLight;

/// One camera (device 0) with light 0, an ideal noise-free sensor (shot noise, read noise, FPN,
/// ambient off; 1 e/DN, 16 bit, black 0, huge full well) with sinusoidal light and gate.
Scene ideal_scene(std::uint32_t width, std::uint32_t height) {
  Scene scene;
  CameraSpec cam;
  cam.width = width;
  cam.height = height;
  SensorSpec& s = cam.sensor;
  s.light_waveform = {WaveformShape::sine, 1, 0.5};
  s.sensor_waveform = {WaveformShape::sine, 1, 0.5};
  s.electrons_per_unit_per_s = 4e7;
  s.ambient_electrons_per_s = 0;
  s.full_well_electrons = 1e12;
  s.conversion_gain_e_per_dn = 1.0;
  s.read_noise_electrons = 0;
  s.black_level_dn = 0;
  s.adc_bits = 16;
  s.shot_noise = false;
  s.fpn_phase_rad = 0;
  s.fpn_amplitude = 0;
  s.fpn_correlation_px = 0;
  scene.cameras.push_back(cam);
  LightSpec light;
  light.device = 0;
  scene.lights.push_back(light);
  return scene;
}

/// A quad of camera 0 at sensor frequency fs, phase ψ, light 0 at fl (on).
QuadDrive quad(double fs, double fl, double psi, double exposure = 1e-3, double start = 0,
               std::uint32_t frequency_index = 1, PhaseScheme scheme = PhaseScheme::single,
               std::uint32_t steps = 1) {
  QuadDrive q;
  q.sensor.sensor_frequency_hz = fs;
  q.sensor.light_frequency_hz = fl;
  q.sensor.phase_rad = psi;
  q.sensor.amplitude = 1;
  q.sensor.exposure_s = float(exposure);
  q.sensor.frequency_index = frequency_index;
  q.sensor.phase_scheme = std::uint32_t(scheme);
  q.sensor.phase_steps = steps;
  q.start_s = start;
  q.lights[0].on = true;
  q.lights[0].frequency_hz = fl;
  q.lights[0].amplitude = 1;
  return q;
}

/// Four buckets ψ = 0, 90°, 180°, 270° appended to `quads`.
void four_buckets(std::vector<QuadDrive>& quads, QuadDrive base) {
  for (int k = 0; k < 4; ++k) {
    base.sensor.phase_rad = k * kPi / 2;
    quads.push_back(base);
  }
}

/// b = (i0 − i180) + i(i270 − i90) of the four quads starting at `first` (baselines.hpp).
cd demodulate(const SensorModel& model, std::size_t first, std::size_t pixel) {
  const double i0 = model.expected_dn(first, pixel), i90 = model.expected_dn(first + 1, pixel);
  const double i180 = model.expected_dn(first + 2, pixel),
               i270 = model.expected_dn(first + 3, pixel);
  return {i0 - i180, i270 - i90};
}

PathReturn dirac(double path, double weight, std::uint8_t light = 0, double rate = 0) {
  PathReturn r;
  r.path_length_m = float(path);
  r.weight = float(weight);
  r.path_rate_mps = float(rate);
  r.light = light;
  return r;
}

/// Image whose pixel p holds returns[p] (CSR).
TransientImage image_of(std::uint32_t width, std::uint32_t height,
                        const std::vector<std::vector<PathReturn>>& per_pixel) {
  TransientImage image;
  image.resize(width, height);
  for (std::size_t p = 0; p < image.pixel_count(); ++p) {
    image.return_begin[p] = std::uint32_t(image.returns.size());
    if (p < per_pixel.size())
      for (const auto& r : per_pixel[p]) image.returns.push_back(r);
  }
  image.return_begin[image.pixel_count()] = std::uint32_t(image.returns.size());
  return image;
}

double relative_error(cd a, cd b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

// ---- demodulation: the analytic b_j ---------------------------------------------------------

// Sine light ½ + ½cos and gate ½ + ½cos: c_1 = S_1 L_1 = 1/16, so a bucket's AC part is
// 2 T k Re(c_1 e^{iψ} H) and b = 4 c_1 T k H = (T k / 4)·H(j f) with H(ν) = Σ w e^{+i2πνL/c}
// (transient.hpp); K real positive checks the sign convention of core/baselines.hpp.
TEST(SensorModelDemodulation, PureSinusoidGivesAnalyticMoments) {
  Scene scene = ideal_scene(5, 1);
  const double k = scene.cameras[0].sensor.electrons_per_unit_per_s;
  TransientImage image = image_of(5, 1,
                                  {{dirac(3.7, 1.0)},
                                   {dirac(2.0, 0.7), dirac(5.3, 0.2), dirac(11.9, 0.05)},
                                   {},
                                   {},
                                   {dirac(0.0, 2.0)}});
  // Pixel 2: an EMG return (seed 000 Fig. 11b); pixel 3: a binned transient.
  PathReturn emg = dirac(4.1, 0.8);
  emg.kind = ReturnKind::emg;
  emg.sigma_m = 0.12f;
  emg.decay_m = 0.4f;
  image.returns.insert(image.returns.begin() + image.return_begin[2], emg);
  for (std::size_t p = 3; p <= 5; ++p) ++image.return_begin[p];
  image.bin_start_m = 3.0;
  image.bin_width_m = 0.05;
  image.bin_count = 40;
  image.bin_lights = {0};
  image.bins.assign(5 * 40, 0.0f);
  for (std::uint32_t b = 0; b < 40; ++b) image.bins[3 * 40 + b] = 0.01f * float(1 + (b % 7));

  const double f = 23e6, exposure = 1e-3;
  std::vector<QuadDrive> quads;
  for (std::uint32_t j = 1; j <= 4; ++j) four_buckets(quads, quad(j * f, j * f, 0, exposure, 0, j));
  SensorModel model(scene, 0);
  model.precompute(image, quads);
  const double gain = exposure * k / 4.0;
  double worst = 0;
  for (std::uint32_t j = 1; j <= 4; ++j)
    for (std::size_t p = 0; p < 5; ++p) {
      const cd expected = gain * characteristic(image, p, 0, j * f);
      const cd measured = demodulate(model, 4 * (j - 1), p);
      if (std::abs(expected) < 1e-3 * gain) continue;  // (all pixels have signal here)
      worst = std::max(worst, relative_error(measured, expected));
    }
  EXPECT_LT(worst, 1e-9);
  // Pixel 0 alone: b_1 = K·w·e^{+i2πfL/c}, phase positive and equal to 2πfL/c mod 2π.
  const cd b1 = demodulate(model, 0, 0);
  const double phase = std::remainder(2 * kPi * f * double(3.7f) / kC, 2 * kPi);
  EXPECT_NEAR(std::arg(b1), phase, 1e-9);
  EXPECT_NEAR(std::abs(b1), gain * 1.0, 1e-9 * gain);
  // zeroth_moment_gain for low-frequency b_0 quads is the same |b| per a.u. (Dirac at any path).
  std::vector<QuadDrive> zeroth;
  four_buckets(zeroth, quad(0.9e6, 0.9e6, 0, exposure, 0, 0));
  EXPECT_NEAR(model.zeroth_moment_gain(zeroth), gain, 1e-9 * gain);
  // ZerothMoment::estimated (no frequency_index 0 quads): the scale of the b_1 quads.
  EXPECT_NEAR(model.zeroth_moment_gain(quads), gain, 1e-9 * gain);
}

// An ambient light, the DC of the light and the black level cancel in both differences
// (baselines.hpp); the DC level itself is T k S_0 (ambient/k + L_0 Σ w) + black.
TEST(SensorModelDemodulation, AmbientAndDcCancelInDifferences) {
  Scene scene = ideal_scene(1, 1);
  scene.cameras[0].sensor.ambient_electrons_per_s = 3e6;
  scene.cameras[0].sensor.black_level_dn = 100;
  scene.cameras[0].sensor.conversion_gain_e_per_dn = 2.0;
  const auto& s = scene.cameras[0].sensor;
  TransientImage image = image_of(1, 1, {{dirac(7.0, 0.5)}});
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(20e6, 20e6, 0));
  SensorModel model(scene, 0);
  model.precompute(image, quads);
  const double T = 1e-3;
  const double dc = T * 0.5 * (s.ambient_electrons_per_s + s.electrons_per_unit_per_s * 0.5 * 0.5);
  double mean = 0;
  for (int q = 0; q < 4; ++q) mean += model.expected_dn(q, 0) / 4;
  EXPECT_NEAR(mean, dc / 2.0 + 100, 1e-9 * mean);
  const cd expected =
      T * s.electrons_per_unit_per_s / 4.0 / 2.0 * characteristic(image, 0, 0, 20e6);
  EXPECT_LT(relative_error(demodulate(model, 0, 0), expected), 1e-9);
}

// Unmodulated b_0 (ZerothMoment::unmodulated): constant light at its mean a·L_0 minus light off.
TEST(SensorModelDemodulation, UnmodulatedZerothMomentGain) {
  Scene scene = ideal_scene(1, 1);
  scene.cameras[0].sensor.light_waveform = {WaveformShape::square, 15, 0.5};
  scene.cameras[0].sensor.sensor_waveform = {WaveformShape::square, 15, 0.5};
  TransientImage image = image_of(1, 1, {{dirac(5.0, 1.0)}});
  std::vector<QuadDrive> quads{quad(20e6, 0, 0, 1e-3, 0, 0), quad(20e6, 0, 0, 1e-3, 0, 0)};
  quads[1].lights[0].on = false;
  SensorModel model(scene, 0);
  model.precompute(image, quads);
  const double k = scene.cameras[0].sensor.electrons_per_unit_per_s;
  const double expected = 1e-3 * k * 0.5 * 0.5;  // T k S_0 L_0 per a.u.
  EXPECT_NEAR(model.expected_dn(0, 0) - model.expected_dn(1, 0), expected, 1e-9 * expected);
  EXPECT_NEAR(model.zeroth_moment_gain(quads), expected, 1e-9 * expected);
}

// ---- waveforms and phase schemes (seed 000 Sec. 4.1, Eq. 3, Fig. 3) --------------------------

/// RMS deviation of the effective correlation from its best-fit sinusoid relative to the
/// sinusoid, with the even harmonics that four-bucket differences cancel excluded:
/// sqrt(Σ_{odd h ≥ 3} |c_h|²) / |c_1| (Parseval).
double odd_harmonic_distortion(const std::array<cd, 32>& c) {
  double power = 0;
  for (int h = 3; h < 32; h += 2) power += std::norm(c[h]);
  return std::sqrt(power) / std::abs(c[1]);
}

// Square light × square gate (duty ½, band 15) correlate to a triangle: c_h = 1/(π²h²) for odd h,
// distortion sqrt(Σ_{odd h=3..15} h⁻⁴) = 12.1 %. Arccos-phase sampling with n = 8 (Eq. 3) leaves
// 0.51 % (Fig. 3: "close to a sinusoidal"): |c_3/c_1| = 3.56e-3, |c_5/c_1| = 8.8e-4,
// |c_7/c_1| = 8.9e-4, |c_9/c_1| = 2.05e-3 (values of Eq. 3's Fourier series, this test's formula).
TEST(SensorModelSchemes, ArccosPhaseSamplingSuppressesHarmonics) {
  const WaveformSpec square{WaveformShape::square, 15, 0.5};
  const auto single = effective_correlation(square, square, PhaseScheme::single, 1);
  const auto arccos = effective_correlation(square, square, PhaseScheme::arccos, 8);
  for (int h = 1; h <= 15; h += 2) EXPECT_NEAR(single[h].real(), 1 / (kPi * kPi * h * h), 1e-15);
  EXPECT_NEAR(odd_harmonic_distortion(single), 0.1210, 5e-4);
  EXPECT_NEAR(odd_harmonic_distortion(arccos), 0.00507, 5e-5);
  EXPECT_LT(odd_harmonic_distortion(arccos), odd_harmonic_distortion(single) / 20);
  // Independent evaluation of Eq. 3: F_h = (1/n) Σ_k e^{−ih(θ_k − θ̄)}, θ_k = arccos(1 − (2k+1)/n).
  cd f1 = 0;
  for (int k = 0; k < 8; ++k) f1 += std::polar(1.0 / 8, -std::acos(1.0 - (2.0 * k + 1) / 8));
  const double centre = -std::arg(f1);
  for (int h = 0; h < 32; ++h) {
    cd f = 0;
    for (int kk = 0; kk < 8; ++kk)
      f += std::polar(1.0 / 8, -h * (std::acos(1.0 - (2.0 * kk + 1) / 8) - centre));
    EXPECT_LT(std::abs(arccos[h] - single[h] * f), 1e-15) << h;
  }
  EXPECT_NEAR(std::abs(arccos[3] / arccos[1]), 3.556e-3, 2e-6);
  EXPECT_NEAR(std::abs(arccos[5] / arccos[1]), 8.80e-4, 2e-6);
  EXPECT_NEAR(std::abs(arccos[7] / arccos[1]), 8.87e-4, 2e-6);
  EXPECT_NEAR(std::abs(arccos[9] / arccos[1]), 2.052e-3, 2e-6);
  EXPECT_NEAR(std::arg(arccos[1]), 0.0, 1e-12);  // the scheme keeps the phase reference
  // Triangle light × square gate and sine waveforms: sine has no harmonics to suppress.
  const WaveformSpec sine{WaveformShape::sine, 15, 0.5};
  const auto sines = effective_correlation(sine, sine, PhaseScheme::arccos, 8);
  for (int h = 2; h < 32; ++h) EXPECT_EQ(std::abs(sines[h]), 0.0);
}

// Harmonic cancellation n = 3 (seed 000 Sec. 4.1): Σ_k sin((k+1)π/(n+1))·s(φ − kπ/(n+1)) is free
// of the odd harmonics 3..2n−1 = 5; compare against that formula evaluated directly.
TEST(SensorModelSchemes, HarmonicCancellationZeroesHarmonicsUpTo2nMinus1) {
  const WaveformSpec square{WaveformShape::square, 15, 0.5};
  const auto single = effective_correlation(square, square, PhaseScheme::single, 1);
  const auto hc = effective_correlation(square, square, PhaseScheme::harmonic_cancellation, 3);
  EXPECT_LT(std::abs(hc[3]), 1e-16);
  EXPECT_LT(std::abs(hc[5]), 1e-16);
  EXPECT_GT(std::abs(hc[7]), 0.01 * std::abs(hc[1]));  // 7 = 2n + 1 survives
  double norm = 0;
  for (int k = 0; k < 3; ++k) norm += std::sin((k + 1) * kPi / 4);
  cd f1 = 0;
  for (int k = 0; k < 3; ++k)
    f1 += std::sin((k + 1) * kPi / 4) / norm * std::polar(1.0, -k * kPi / 4);
  for (int h = 0; h < 32; ++h) {
    cd f = 0;
    for (int k = 0; k < 3; ++k)
      f += std::sin((k + 1) * kPi / 4) / norm * std::polar(1.0, -h * (k * kPi / 4 + std::arg(f1)));
    EXPECT_LT(std::abs(hc[h] - single[h] * f), 1e-15) << h;
  }
}

// Through the sensor model: square waveforms of duty 0.3 (even harmonics present), harmonic
// cancellation n = 3. Bucket ψ carries 2Re(c_h e^{ihψ} X_h), X_h = a T k H(h f), so the
// four-bucket combination keeps h ≡ 1 (mod 4) as c_h X_h, h ≡ 3 (mod 4) as conj(c_h X_h), and
// cancels every even h exactly; with c_3 = c_5 = 0 the first alias is h = 7.
TEST(SensorModelSchemes, FourBucketsCancelEvenHarmonicsUnderHarmonicCancellation) {
  Scene scene = ideal_scene(2, 1);
  auto& s = scene.cameras[0].sensor;
  s.light_waveform = {WaveformShape::square, 15, 0.3};
  s.sensor_waveform = {WaveformShape::square, 15, 0.3};
  TransientImage image = image_of(2, 1, {{dirac(4.2, 1.0)}, {dirac(2.5, 0.6), dirac(6.1, 0.3)}});
  const double f = 20e6, T = 1e-3;
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(f, f, 0, T, 0, 1, PhaseScheme::harmonic_cancellation, 3));
  SensorModel model(scene, 0);
  model.precompute(image, quads);
  const auto c = effective_correlation(s.light_waveform, s.sensor_waveform,
                                       PhaseScheme::harmonic_cancellation, 3);
  EXPECT_GT(std::abs(c[2]), 0.05 * std::abs(c[1]));  // even harmonics are really there
  // Components with |c_h| ≤ 1e-4·max|c_h| are dropped by design (docs: negligible harmonics);
  // the reference drops the same ones (their total is < 1e-3 of b here).
  double largest = 0;
  for (int h = 1; h < 32; ++h) largest = std::max(largest, std::abs(c[h]));
  for (std::size_t p = 0; p < 2; ++p) {
    cd expected = 0;
    for (int h = 1; h < 32; ++h) {
      if (std::abs(c[h]) <= 1e-4 * largest) continue;
      const cd x = c[h] * T * s.electrons_per_unit_per_s * characteristic(image, p, 0, h * f);
      if (h % 4 == 1) expected += 4.0 * x;
      if (h % 4 == 3) expected += 4.0 * std::conj(x);
    }
    EXPECT_LT(relative_error(demodulate(model, 0, p), expected), 1e-9) << p;
  }
}

// ---- Doppler: heterodyne / homodyne (seed 002 Eqs. 6–8, core/doppler.hpp) --------------------

// A Dirac moving at radial velocity v (path rate −2v, colocated light), light f, sensor f
// (homodyne) and f + k/T (heterodyne), f·T integral (Eq. 6). The complex four-bucket ratio must
// equal r = −x/(k − x), x = 2vfT/c: exact in this model (the finite-exposure integral of the
// received frequency f(1 − L'/c)); the only approximation against the physical integral is dropping
// the sum-frequency terms, relative size ~1/(4π f T) = 3.5e-9 at 23 MHz, 1 ms.
TEST(SensorModelDoppler, HeterodyneHomodyneRatioIsExactFiniteExposureForm) {
  const std::vector<double> velocities{1, 10, 99, 500, -99};
  const auto n = std::uint32_t(velocities.size());
  Scene scene = ideal_scene(n, 1);
  const double T = 1e-3;
  const double f = core::nearest_orthogonal_frequency(T, 23e6);
  const double t = 0.25;  // scene time of the render and of all quads' starts [s]
  std::vector<std::vector<PathReturn>> returns;
  for (double v : velocities) returns.push_back({dirac(6.0 + v * 1e-3, 1.0, 0, -2 * v)});
  TransientImage image = image_of(n, 1, returns);
  image.time_s = t;
  for (std::int64_t k : {1, 2, -3}) {
    std::vector<QuadDrive> quads;
    four_buckets(quads, quad(f, f, 0, T, t));
    four_buckets(quads, quad(core::orthogonal_partner_frequency(f, T, k), f, 0, T, t));
    SensorModel model(scene, 0);
    model.precompute(image, quads);
    for (std::uint32_t p = 0; p < n; ++p) {
      const cd ratio = demodulate(model, 4, p) / demodulate(model, 0, p);
      const double exact =
          core::doppler_ratio_exact(core::doppler_shift_hz(velocities[p], f), T, k);
      EXPECT_LT(std::abs(ratio - exact), 1e-6 * std::abs(exact))
          << "v = " << velocities[p] << ", k = " << k << ": " << ratio << " vs " << exact;
    }
  }
  // A static Dirac gives exactly no heterodyne signal (orthogonal pair, Eq. 6–7).
  TransientImage still = image_of(1, 1, {{dirac(6.0, 1.0)}});
  Scene one = ideal_scene(1, 1);
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(f, f, 0, T, 0));
  four_buckets(quads, quad(core::orthogonal_partner_frequency(f, T, 1), f, 0, T, 0));
  SensorModel model(one, 0);
  model.precompute(still, quads);
  EXPECT_LT(std::abs(demodulate(model, 4, 0)), 1e-12 * std::abs(demodulate(model, 0, 0)));
}

// A moving return is carried from the start of the set's first exposure (when the transient is
// taken) to each quad's start: a homodyne b at Δt later reads the path L + (dL/dt)·Δt, up to
// the finite-exposure factor e^{−iπx} sinc(x) with x = −f (dL/dt) T / c (the same for both sets).
// The time base of start_s is free: shifting every start by 100 s changes nothing.
TEST(SensorModelDoppler, MovingReturnIsCarriedToEachExposure) {
  Scene scene = ideal_scene(1, 1);
  const double T = 1e-3, f = 20e6, rate = -400.0, dt = 0.0125;
  TransientImage image = image_of(1, 1, {{dirac(7.0, 1.0, 0, rate)}});
  auto expected_dn = [&](double offset) {
    std::vector<QuadDrive> quads;
    four_buckets(quads, quad(f, f, 0, T, offset));
    four_buckets(quads, quad(f, f, 0, T, offset + dt));
    SensorModel model(scene, 0);
    model.precompute(image, quads);
    return std::pair{demodulate(model, 0, 0), demodulate(model, 4, 0)};
  };
  const auto [first, later] = expected_dn(0.0);
  const double kappa = 2 * kPi * f / kC;
  EXPECT_NEAR(std::arg(later / first), std::remainder(kappa * rate * dt, 2 * kPi), 1e-9);
  EXPECT_NEAR(std::abs(later / first), 1.0, 1e-12);
  const double x = -f * rate * T / kC;  // Doppler cycles per exposure
  const cd g = std::polar(std::sin(kPi * x) / (kPi * x), -kPi * x);
  const cd expected = 1e-3 * scene.cameras[0].sensor.electrons_per_unit_per_s / 4 *
                      std::polar(1.0, kappa * double(7.0f)) * g;
  EXPECT_LT(relative_error(first, expected), 1e-9);
  const auto [first_shifted, later_shifted] = expected_dn(100.0);
  EXPECT_LT(relative_error(first_shifted, first), 1e-9);
  EXPECT_LT(relative_error(later_shifted, later), 1e-9);
}

// ---- multi-device interference (seed 002 Eqs. 9–10, Fig. 6) ----------------------------------

struct BeatResult {
  double peak_to_peak_rad;
  double max_abs_rad;
};

/// Camera 0 (light 0) sees its own return at 6 m and camera 1's light 1 at 8.3 m with 0.3 of
/// the weight. Light 1 runs at f1 with a clock offset; frames at 30 fps, quads 1.2 ms apart.
/// Returns the phase error of camera 0's b_1 against light 1 off, over 30 frames.
BeatResult beat_error(double f0, double f1, double ppm1, bool through_expose = false) {
  Scene scene = ideal_scene(1, 1);
  scene.cameras.push_back(scene.cameras[0]);
  scene.cameras[1].sensor.clock_offset_ppm = ppm1;
  LightSpec second;
  second.device = 1;
  scene.lights.push_back(second);
  TransientImage image = image_of(1, 1, {{dirac(6.0, 1.0, 0), dirac(8.3, 0.3, 1)}});
  const double T = 1e-3;
  auto frame_quads = [&](int frame, bool other_on) {
    std::vector<QuadDrive> quads;
    for (int b = 0; b < 4; ++b) {
      QuadDrive q = quad(f0, f0, b * kPi / 2, T, frame / 30.0 + b * 1.2e-3);
      q.lights[1].on = other_on;
      q.lights[1].frequency_hz = f1;
      q.lights[1].amplitude = 1;
      q.lights[1].phase_rad = 0.4;
      q.lights[1].clock_offset_ppm = ppm1;
      quads.push_back(q);
    }
    return quads;
  };
  SensorModel reference(scene, 0);
  reference.precompute(image, frame_quads(0, false));
  const cd clean = demodulate(reference, 0, 0);
  SensorModel model(scene, 0);
  model.precompute(image, frame_quads(0, true));
  std::vector<std::uint16_t> dn(4);
  double lo = 1e9, hi = -1e9, worst = 0;
  for (int frame = 0; frame < 30; ++frame) {
    const auto quads = frame_quads(frame, true);
    cd b;
    if (through_expose) {
      ExposureInfo info;
      model.expose(frame, quads, dn, &info);
      b = {double(dn[0]) - dn[2], double(dn[3]) - dn[1]};
    } else {
      SensorModel at_frame(scene, 0);
      at_frame.precompute(image, quads);
      b = demodulate(at_frame, 0, 0);
    }
    const double error = std::arg(b / clean);
    lo = std::min(lo, error);
    hi = std::max(hi, error);
    worst = std::max(worst, std::fabs(error));
  }
  return {hi - lo, worst};
}

TEST(SensorModelInterference, SameFrequencyBeatsDifferentFrequencyDoesNot) {
  // Same nominal 23 MHz, camera 1's oscillator 0.5 ppm off: Δ = 11.5 Hz beat, which moves the
  // interfering phasor by 2πΔ/30 = 2.4 rad per frame; with 0.3 relative weight the phase error
  // swings by ~2·asin(0.3) ≈ 0.6 rad peak-to-peak (seed 002 Fig. 1 / Fig. 6 top right).
  const BeatResult same = beat_error(23e6, 23e6, 0.5);
  EXPECT_GT(same.peak_to_peak_rad, 0.1);
  // 23 vs 24 MHz, T = 1 ms: 1000 beat cycles per exposure integrate to (almost) nothing
  // (Eq. 10; Fig. 6 bottom right), even with the 0.5 ppm offset (ΔT = 1000.012).
  const BeatResult different = beat_error(23e6, 24e6, 0.5);
  EXPECT_LT(different.max_abs_rad, 1e-4);
  // The beat through expose() (rotating the precomputed phasor by 2πΔ·(t0 − t0_pre), then
  // quantised at 1 e/DN, ~2e4 DN of signal) matches re-precomputing per frame.
  const BeatResult rotated = beat_error(23e6, 23e6, 0.5, true);
  EXPECT_NEAR(rotated.peak_to_peak_rad, same.peak_to_peak_rad, 2e-3);
}

// ---- fixed pattern, drift, outliers ----------------------------------------------------------

double correlation_at(std::span<const float> v, std::uint32_t w, std::uint32_t h, int lag) {
  double mean = 0;
  for (float x : v) mean += x;
  mean /= double(v.size());
  double var = 0, cov = 0;
  std::size_t n = 0;
  for (float x : v) var += (x - mean) * (x - mean);
  var /= double(v.size());
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x + lag < w; ++x, ++n)
      cov += (v[y * w + x] - mean) * (v[y * w + x + lag] - mean);
  return cov / double(n) / var;
}

// The phase map at the base frequency has the requested RMS, the gain map the requested RMS,
// and both have the correlation exp(−Δ²/(2ℓ²)) (a Gaussian blur of σ = ℓ/√2 of white noise).
TEST(SensorModelCalibrationTargets, FixedPatternHasRequestedRmsAndCorrelation) {
  Scene scene = ideal_scene(320, 240);
  auto& s = scene.cameras[0].sensor;
  s.fpn_phase_rad = 0.05;
  s.fpn_amplitude = 0.03;
  s.fpn_correlation_px = 8;
  const double f = scene.cameras[0].capture.base_frequency_hz;
  SensorModel model(scene, 0);
  const auto delay = model.fpn_delay_s();
  const auto gain = model.fpn_gain();
  ASSERT_EQ(delay.size(), 320u * 240u);
  double phase_power = 0, gain_power = 0, gain_mean = 0;
  for (std::size_t p = 0; p < delay.size(); ++p) {
    phase_power += std::pow(2 * kPi * f * delay[p], 2);
    gain_mean += gain[p];
  }
  gain_mean /= double(gain.size());
  for (float g : gain) gain_power += (g - gain_mean) * (g - gain_mean);
  EXPECT_NEAR(std::sqrt(phase_power / double(delay.size())), 0.05, 1e-4);
  EXPECT_NEAR(std::sqrt(gain_power / double(gain.size())), 0.03, 1e-4);
  EXPECT_NEAR(gain_mean, 1.0, 1e-6);
  // Correlation averaged over 16 maps (gain and delay of seeds 1..8): one 320×240 map holds
  // only ~200 independent patches of size ℓ, so its own estimate scatters by ~0.07.
  std::array<double, 4> lags{1, 8, 16, 40}, mean_correlation{};
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Scene seeded = scene;
    seeded.cameras[0].sensor.fpn_seed = seed;
    SensorModel m(seeded, 0);
    for (auto map : {m.fpn_delay_s(), m.fpn_gain()})
      for (std::size_t i = 0; i < lags.size(); ++i)
        mean_correlation[i] += correlation_at(map, 320, 240, int(lags[i])) / 16;
  }
  EXPECT_NEAR(mean_correlation[0], std::exp(-1.0 / 128), 0.01);  // exp(−Δ²/(2ℓ²))
  EXPECT_NEAR(mean_correlation[1], std::exp(-0.5), 0.06);
  EXPECT_NEAR(mean_correlation[2], std::exp(-2.0), 0.06);
  EXPECT_NEAR(mean_correlation[3], 0.0, 0.06);
  // The fixed pattern reaches the signal: pixel p's b_1 is rotated by 2πf·delay_p, scaled by g_p.
  TransientImage image;
  image.resize(320, 240);
  for (std::size_t p = 0; p < image.pixel_count(); ++p) {
    image.return_begin[p] = std::uint32_t(p);
    image.returns.push_back(dirac(5.0, 1.0));
  }
  image.return_begin.back() = std::uint32_t(image.pixel_count());
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(f, f, 0));
  model.precompute(image, quads);
  const double k = s.electrons_per_unit_per_s * 1e-3 / 4;
  for (std::size_t p : {0u, 1234u, 76799u}) {
    const cd expected = k * gain[p] * std::polar(1.0, 2 * kPi * f * (5.0 / kC + double(delay[p])));
    EXPECT_LT(relative_error(demodulate(model, 0, p), expected), 1e-9);
  }
  // Different devices (fpn_seed, else sensor_id) draw different maps; the same one the same map.
  SensorModel again(scene, 0);
  EXPECT_EQ(again.fpn_delay_s()[777], delay[777]);
  Scene other_id = scene;
  other_id.cameras[0].sensor_id = 1;
  SensorModel other(other_id, 0);
  EXPECT_NE(other.fpn_delay_s()[777], delay[777]);
}

// The fixed pattern is the device's (SensorSpec::fpn_seed), not the noise seed's: a calibration
// table recorded under one render.seed must match the same camera under another.
TEST(SensorModelCalibrationTargets, FixedPatternFollowsFpnSeedNotNoiseSeed) {
  Scene scene = ideal_scene(64, 48);
  SensorSpec& s = scene.cameras[0].sensor;
  s.fpn_phase_rad = 0.05;
  s.fpn_amplitude = 0.03;
  s.fpn_correlation_px = 4;
  s.shot_noise = true;
  s.read_noise_electrons = 6;
  s.full_well_electrons = 1e6;
  const double f = 23e6;
  Scene reseeded = scene;
  reseeded.render.seed = scene.render.seed + 41;
  SensorModel a(scene, 0), b(reseeded, 0);
  const auto equal_maps = [](const SensorModel& x, const SensorModel& y) {
    return std::equal(x.fpn_gain().begin(), x.fpn_gain().end(), y.fpn_gain().begin(),
                      y.fpn_gain().end()) &&
           std::equal(x.fpn_delay_s().begin(), x.fpn_delay_s().end(), y.fpn_delay_s().begin(),
                      y.fpn_delay_s().end());
  };
  EXPECT_TRUE(equal_maps(a, b));
  // ... while the noise does follow render.seed.
  const TransientImage image =
      image_of(64, 48, std::vector<std::vector<PathReturn>>(64 * 48, std::vector{dirac(5.0, 1.0)}));
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(f, f, 0));
  a.precompute(image, quads);
  b.precompute(image, quads);
  for (std::size_t p : {0u, 777u, 3071u})
    EXPECT_EQ(a.expected_dn(0, p), b.expected_dn(0, p));  // same FPN: same means
  std::vector<std::uint16_t> ia(4 * 64 * 48), ib(ia.size());
  a.expose(0, quads, ia);
  b.expose(0, quads, ib);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < ia.size(); ++i) differing += ia[i] != ib[i] ? 1 : 0;
  EXPECT_GT(differing, ia.size() / 2);  // σ ≈ 24 DN of shot noise: almost every pixel differs
  // A different fpn_seed is a different device; an explicit fpn_seed replaces the sensor_id one.
  Scene other_device = scene;
  other_device.cameras[0].sensor.fpn_seed = 12345;
  SensorModel c(other_device, 0);
  EXPECT_FALSE(equal_maps(a, c));
  EXPECT_NE(a.fpn_gain()[777], c.fpn_gain()[777]);
  EXPECT_NE(a.fpn_delay_s()[777], c.fpn_delay_s()[777]);
  other_device.cameras[0].sensor.fpn_seed = 12346;
  SensorModel d(other_device, 0);
  EXPECT_FALSE(equal_maps(c, d));
  // Independent of the camera's index in the scene: the same device listed second.
  Scene two = scene;
  two.cameras.insert(two.cameras.begin(), scene.cameras[0]);
  two.cameras[0].sensor_id = 7;
  SensorModel second(two, 1);
  EXPECT_TRUE(equal_maps(a, second));
}

// Thermal drift: delay(t) = (rate/(2π f))·τ·(1 − e^{−t/τ}) (docs), so the measured phase at the
// base frequency moves by rate·τ·(1 − e^{−t/τ}); checked through expose() at t = 0, 60, 600 s.
TEST(SensorModelCalibrationTargets, ThermalDriftMovesPhaseAsSpecified) {
  Scene scene = ideal_scene(1, 1);
  auto& s = scene.cameras[0].sensor;
  s.thermal_drift_rad_per_s = 2e-3;
  s.thermal_drift_tau_s = 300;
  s.electrons_per_unit_per_s = 4e9;  // ~1e6 e of signal: 16-bit DN resolution ~1e-6 rad
  s.conversion_gain_e_per_dn = 40;
  const double f = scene.cameras[0].capture.base_frequency_hz;
  TransientImage image = image_of(1, 1, {{dirac(5.0, 1.0)}});
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(f, f, 0));
  SensorModel model(scene, 0);
  model.precompute(image, quads);
  const cd reference = demodulate(model, 0, 0);
  std::vector<std::uint16_t> dn(4);
  for (double t : {0.0, 60.0, 600.0}) {
    for (auto& q : quads) q.start_s = t;
    ExposureInfo info;
    model.expose(0, quads, dn, &info);
    const cd b{double(dn[0]) - dn[2], double(dn[3]) - dn[1]};
    const double expected = 2e-3 * 300 * -std::expm1(-t / 300);
    EXPECT_NEAR(std::arg(b / reference), expected, 2e-4) << t;
    EXPECT_NEAR(2 * kPi * f * info.drift_delay_s, expected, 1e-12) << t;
  }
}

// Outliers: each take is a synchronisation glitch with probability p (seed 000 Sec. 6: 5–10 %),
// all its quads slipped by one phase; ExposureInfo flags exactly those takes.
TEST(SensorModelCalibrationTargets, OutlierTakesAppearAtRequestedRate) {
  Scene scene = ideal_scene(2, 1);
  scene.cameras[0].sensor.outlier_probability = 0.07;
  scene.cameras[0].sensor.electrons_per_unit_per_s = 4e9;
  scene.cameras[0].sensor.conversion_gain_e_per_dn = 40;
  const double f = scene.cameras[0].capture.base_frequency_hz;
  TransientImage image = image_of(2, 1, {{dirac(5.0, 1.0)}, {dirac(9.0, 0.5)}});
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(f, f, 0));
  four_buckets(quads, quad(2 * f, 2 * f, 0, 1e-3, 0, 2));
  SensorModel model(scene, 0);
  model.precompute(image, quads);
  const cd ref1 = demodulate(model, 0, 0), ref2 = demodulate(model, 4, 0);
  std::vector<std::uint16_t> dn(8 * 2);
  int outliers = 0;
  for (std::uint64_t take = 0; take < 2000; ++take) {
    ExposureInfo info;
    model.expose(take, quads, dn, &info);
    const cd b1{double(dn[0]) - dn[4], double(dn[6]) - dn[2]};
    const cd b2{double(dn[8]) - dn[12], double(dn[14]) - dn[10]};
    const double slip1 = std::arg(b1 / ref1), slip2 = std::arg(b2 / ref2);
    if (info.outlier) {
      ++outliers;
      EXPECT_GE(std::fabs(info.glitch_phase_rad), 0.3);
      EXPECT_LE(std::fabs(info.glitch_phase_rad), 3.0);
      EXPECT_NEAR(slip1, info.glitch_phase_rad, 1e-4);
      // A delay: twice the phase at twice the frequency (wrapped).
      EXPECT_NEAR(std::remainder(slip2 - 2 * info.glitch_phase_rad, 2 * kPi), 0.0, 2e-4);
    } else {
      EXPECT_NEAR(slip1, 0.0, 1e-4);
      EXPECT_EQ(info.glitch_phase_rad, 0.0);
    }
  }
  EXPECT_NEAR(outliers / 2000.0, 0.07, 0.02);
}

// ---- validation ------------------------------------------------------------------------------

std::string construction_error(const Scene& scene) {
  try {
    SensorModel model(scene, 0);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SensorModelValidation, BadSensorSpecNamesFieldAndValue) {
  Scene scene = ideal_scene(4, 4);
  EXPECT_EQ(construction_error(scene), "");
  scene.cameras[0].sensor.adc_bits = 20;
  EXPECT_EQ(construction_error(scene), "cameras[0].sensor.adc_bits: must be 1..16 (value: 20)");
  auto check = [&](auto mutate, const std::string& field, const std::string& value) {
    Scene s = ideal_scene(4, 4);
    mutate(s.cameras[0].sensor);
    const std::string what = construction_error(s);
    EXPECT_NE(what.find("cameras[0].sensor." + field + ": must be"), std::string::npos)
        << field << " -> " << what;
    EXPECT_NE(what.find("(value: " + value + ")"), std::string::npos) << what;
  };
  check([](SensorSpec& s) { s.conversion_gain_e_per_dn = 0; }, "conversion_gain_e_per_dn", "0");
  check([](SensorSpec& s) { s.full_well_electrons = -5; }, "full_well_electrons", "-5");
  check([](SensorSpec& s) { s.read_noise_electrons = NAN; }, "read_noise_electrons", "nan");
  check([](SensorSpec& s) { s.outlier_probability = 1.5; }, "outlier_probability", "1.5");
  check(
      [](SensorSpec& s) {
        s.adc_bits = 12;
        s.black_level_dn = 5000;
      },
      "black_level_dn", "5000");
  check([](SensorSpec& s) { s.light_waveform.duty_cycle = 1.0; }, "light_waveform.duty_cycle", "1");
  check([](SensorSpec& s) { s.sensor_waveform.harmonics = 40; }, "sensor_waveform.harmonics", "40");
  check([](SensorSpec& s) { s.thermal_drift_tau_s = 0; }, "thermal_drift_tau_s", "0");
  check([](SensorSpec& s) { s.fpn_amplitude = -0.1; }, "fpn_amplitude", "-0.1");
  check([](SensorSpec& s) { s.fpn_correlation_px = 100; }, "fpn_correlation_px", "100");
  check([](SensorSpec& s) { s.clock_offset_ppm = 1e5; }, "clock_offset_ppm", "100000");
  check([](SensorSpec& s) { s.electrons_per_unit_per_s = -1; }, "electrons_per_unit_per_s", "-1");
  check([](SensorSpec& s) { s.ambient_electrons_per_s = INFINITY; }, "ambient_electrons_per_s",
        "inf");
  check([](SensorSpec& s) { s.fpn_phase_rad = 4; }, "fpn_phase_rad", "4");
  EXPECT_THROW(SensorModel(scene, 3), std::invalid_argument);

  // precompute: wrong transient size, bad light index, bad drive.
  SensorModel model(ideal_scene(4, 4), 0);
  std::vector<QuadDrive> quads{quad(20e6, 20e6, 0)};
  TransientImage small = image_of(2, 2, {});
  EXPECT_THROW(model.precompute(small, quads), std::invalid_argument);
  TransientImage bad_light = image_of(4, 4, {{dirac(1.0, 1.0, 5)}});
  EXPECT_THROW(model.precompute(bad_light, quads), std::invalid_argument);
  TransientImage fine = image_of(4, 4, {{dirac(1.0, 1.0)}});
  quads[0].sensor.exposure_s = 0;
  try {
    model.precompute(fine, quads);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "quads[0].sensor.exposure_s: must be in (0, 10] s (value: 0)");
  }
  // expose() with spans that do not match writes nothing and says so.
  quads[0].sensor.exposure_s = 1e-3f;
  model.precompute(fine, quads);
  std::vector<std::uint16_t> dn(16, 7);
  ExposureInfo info;
  model.expose(0, {}, dn, &info);
  EXPECT_FALSE(info.valid);
  EXPECT_EQ(dn[0], 7);
  model.expose(0, quads, std::span<std::uint16_t>(dn.data(), 15), &info);
  EXPECT_FALSE(info.valid);
  model.expose(0, quads, dn, &info);
  EXPECT_TRUE(info.valid);
}

// ---- incremental precompute --------------------------------------------------------------

// A moving scene rendered at several times: the incremental precompute (reusing the static part
// of every field where a pixel's static returns did not change) must give exactly what a full
// precompute gives, for every quad and pixel, and the same noisy take; and it must really reuse
// (fewer static-part evaluations after the first frame).
void expect_incremental_equals_full(const std::string& scene_file, std::vector<double> times_s) {
  Scene scene = load_scene(
      (std::filesystem::path(TOFPIPE_SOURCE_DIR) / "sim" / "scenes" / scene_file).string());
  scene.cameras[0].width = 80;  // (a quarter of 320×240 in each axis: fast, same geometry)
  scene.cameras[0].height = 60;
  Renderer renderer(scene, 0);
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan, 1);
  SensorModel incremental(scene, 0), full(scene, 0);
  full.set_incremental_precompute(false);
  ASSERT_TRUE(incremental.incremental_precompute());
  ASSERT_FALSE(full.incremental_precompute());
  TransientImage image;
  std::vector<QuadDrive> drives;
  std::size_t moving_pixels_seen = 0;
  for (std::size_t frame = 0; frame < times_s.size(); ++frame) {
    renderer.render(times_s[frame], image);
    for (std::size_t p = 0; p < image.pixel_count(); ++p)
      for (std::uint32_t r = image.return_begin[p]; r < image.return_begin[p + 1]; ++r)
        if (image.returns[r].path_rate_mps != 0.0f) {
          ++moving_pixels_seen;
          break;
        }
    quad_drives(scene, *plan, 0, 0, times_s[frame], drives);
    incremental.precompute(image, drives);
    full.precompute(image, drives);
    if (frame > 0) {
      EXPECT_LT(incremental.last_precompute_pixel_evaluations(),
                full.last_precompute_pixel_evaluations() / 4)
          << scene_file << " frame " << frame;
    }
    std::size_t mismatches = 0;
    for (std::size_t q = 0; q < drives.size(); ++q)
      for (std::size_t p = 0; p < image.pixel_count(); ++p)
        mismatches += incremental.expected_dn(q, p) != full.expected_dn(q, p) ? 1 : 0;
    EXPECT_EQ(mismatches, 0u) << scene_file << " frame " << frame;
    std::vector<std::uint16_t> a(drives.size() * image.pixel_count()), b(a.size());
    ExposureInfo ia, ib;
    incremental.expose(frame, drives, a, &ia);
    full.expose(frame, drives, b, &ib);
    ASSERT_TRUE(ia.valid && ib.valid);
    EXPECT_TRUE(a == b) << scene_file << " frame " << frame;
    EXPECT_EQ(ia.saturated_pixels, ib.saturated_pixels);
  }
  EXPECT_GT(moving_pixels_seen, 0u) << scene_file << ": the test needs moving returns";
}

TEST(SensorModelIncremental, ProjectileFramesEqualFullPrecompute) {
  // The 99 m/s pellet crosses the view around t = 0.039 s (y = −3.656 + 93.03 t).
  expect_incremental_equals_full("projectile.yaml", {0.032, 0.036, 0.040, 0.044});
}

TEST(SensorModelIncremental, FanFramesEqualFullPrecompute) {
  expect_incremental_equals_full("fan.yaml", {0.0, 1.0 / 30, 2.0 / 30});
}

TEST(SensorModelIncremental, ChangedDrivesRecomputeEverything) {
  // A new key (another frequency) has no previous static part: a full evaluation, still equal.
  Scene scene = ideal_scene(16, 8);
  const TransientImage image =
      image_of(16, 8, std::vector<std::vector<PathReturn>>(16 * 8, std::vector{dirac(5.0, 1.0)}));
  SensorModel incremental(scene, 0), full(scene, 0);
  full.set_incremental_precompute(false);
  for (double f : {20e6, 20e6, 40e6}) {
    std::vector<QuadDrive> quads;
    four_buckets(quads, quad(f, f, 0));
    incremental.precompute(image, quads);
    full.precompute(image, quads);
    for (std::size_t q = 0; q < 4; ++q)
      for (std::size_t p = 0; p < 16 * 8; ++p)
        ASSERT_EQ(incremental.expected_dn(q, p), full.expected_dn(q, p)) << f;
  }
  EXPECT_EQ(incremental.last_precompute_pixel_evaluations(), 16u * 8u);  // one key, all pixels
  std::vector<QuadDrive> quads;
  four_buckets(quads, quad(40e6, 40e6, 0));
  incremental.precompute(image, quads);
  EXPECT_EQ(incremental.last_precompute_pixel_evaluations(), 0u);  // nothing changed
}

}  // namespace
}  // namespace tofpipe::sim
