// Calibration round trip through the real simulator (issue 5): sim/scenes/calibration.yaml (seed
// 000 Sec. 4.2, Fig. 4: one Dirac per pixel at a known short path, fixed-pattern phase offsets and
// gains on, 5 % glitched takes) records the table, then another scene seen by the same camera
// (the two sparse returns of sim/scenes/fig11a_sparse.yaml, seed 000 Fig. 11a) is calibrated with
// it; the residual phase error of every harmonic must be < 1 mrad.
//
// The sensor is made exact for this test — no shot or read noise, sine modulation (no harmonics to
// wiggle the phase with range), a 16-bit ADC at 0.5 e/DN (rounding ≪ 1 mrad) — so that what
// remains is the calibration itself: FPN delay and gain per pixel, the arccos scheme's phase
// offset and scale, the low-frequency b_0 phase, and the outlier takes. A second test runs the
// scene as shipped (square waves, shot noise, 12-bit ADC) and checks that calibration removes the
// fixed pattern down to the noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/simulator.hpp"

namespace tofpipe::calibration {
namespace {

using Cd = std::complex<double>;

constexpr std::uint32_t kW = 64, kH = 48;

sim::Scene calibration_scene(bool exact) {
  sim::Scene scene = sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/calibration.yaml");
  auto& camera = scene.cameras.at(0);
  camera.width = kW;
  camera.height = kH;
  if (exact) {
    auto& s = camera.sensor;
    s.shot_noise = false;
    s.read_noise_electrons = 0;
    s.light_waveform = {.shape = sim::WaveformShape::sine, .harmonics = 1};
    s.sensor_waveform = {.shape = sim::WaveformShape::sine, .harmonics = 1};
    s.adc_bits = 16;
    s.conversion_gain_e_per_dn = 0.5;
  }
  return scene;
}

// The same camera (same seed: same fixed pattern) looking at fig11a's two sparse returns.
sim::Scene measurement_scene(const sim::Scene& calibration) {
  sim::Scene scene = calibration;
  scene.name = "calibration_camera_fig11a";
  scene.synthetic_returns =
      sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/fig11a_sparse.yaml").synthetic_returns;
  return scene;
}

struct Frames {
  std::unique_ptr<msgs::RawFrame> raw = std::make_unique<msgs::RawFrame>();
  std::unique_ptr<msgs::GroundTruth> truth = std::make_unique<msgs::GroundTruth>();
};

CalibrationTable record_table(const sim::Scene& scene, std::uint32_t takes,
                              const TakeAveragingParams& averaging, RecordSummary& summary) {
  sim::Simulator simulator(scene, {});
  simulator.prepare();
  Frames f;
  simulator.frame(0, *f.raw, *f.truth);
  MomentDemodulator demodulator;
  demodulator.prepare(*f.raw);
  std::vector<DemodulatedFrame> frames(takes);
  for (std::uint32_t t = 0; t < takes; ++t) {
    simulator.frame(t, *f.raw, *f.truth);
    frames[t].allocate(kW, kH, demodulator.plan().m);
    EXPECT_EQ(demodulator.demodulate(*f.raw, frames[t]), DemodulationResult::ok);
  }
  return CalibrationTable::record(
      demodulator.plan(), frames,
      {.calibration_path_m = scene.synthetic_returns.at(0).path_length_m, .averaging = averaging},
      &summary);
}

struct Residual {
  double rms = 0, worst = 0;
  std::uint32_t outputs = 0;
};

// Calibrates `frames` output frames of `takes` takes each; phase of b_j against the truth.
Residual measure(const sim::Scene& scene, const CalibrationTable& table, std::uint32_t takes,
                 std::uint32_t frames, float sigma_px) {
  sim::Simulator simulator(scene, {});
  simulator.prepare();
  Frames f;
  simulator.frame(0, *f.raw, *f.truth);
  CalibrationConfig config;
  config.takes = takes;
  config.smoothing_sigma_px = sigma_px;
  CalibrationPipeline pipeline;
  pipeline.prepare(config, table, std::span(f.raw->quads.data(), f.raw->quad_count), kW, kH);
  const auto& plan = pipeline.plan();
  auto out = std::make_unique<msgs::MomentFrame>();
  Residual r;
  double sum2 = 0;
  std::size_t count = 0;
  for (std::uint64_t index = 100; r.outputs < frames; ++index) {
    simulator.frame(index, *f.raw, *f.truth);
    if (pipeline.push(*f.raw, *out) != PushResult::frame_ready) continue;
    ++r.outputs;
    const std::size_t n = std::size_t(kW) * kH;
    for (std::size_t p = 0; p < n; ++p) {
      EXPECT_TRUE(out->status[p] == std::uint8_t(core::PixelStatus::ok) ||
                  out->status[p] == std::uint8_t(core::PixelStatus::biased))
          << "pixel " << p << " status " << int(out->status[p]);
      for (std::uint32_t j = 1; j <= plan.m; ++j) {
        Cd truth = 0;
        for (const auto& ret : scene.synthetic_returns)
          truth += ret.weight * std::polar(1.0, core::kTwoPi * plan.frequency_of(j) *
                                                    ret.path_length_m / core::kSpeedOfLight);
        const Cd b(out->moments_re[j * n + p], out->moments_im[j * n + p]);
        const double e = std::abs(std::arg(b / truth));
        sum2 += e * e;
        ++count;
        r.worst = std::max(r.worst, e);
      }
    }
  }
  r.rms = std::sqrt(sum2 / double(count));
  return r;
}

TEST(SimCalibrationRoundTrip, ResidualPhaseErrorBelowOneMilliradian) {
  const sim::Scene calibration = calibration_scene(true);
  RecordSummary summary;
  const CalibrationTable table = record_table(calibration, 20, {}, summary);
  const TableReport report = table.validate();
  ASSERT_TRUE(report.ok) << report.summary();
  const Residual r = measure(measurement_scene(calibration), table, 4, 3, 0.0f);
  std::printf(
      "sim round trip (exact sensor): %u of 20 calibration takes rejected, residual "
      "phase RMS %.3g rad, worst %.3g rad over %u frames\n",
      summary.rejection.rejected_count, r.rms, r.worst, r.outputs);
  EXPECT_LT(r.worst, 1e-3);

  // The control: the same without outlier rejection is worse whenever a glitch was recorded,
  // and an identity table (no calibration) leaves the fixed pattern and the scheme's offset.
  if (summary.rejection.rejected_count > 0) {
    RecordSummary blind;
    const CalibrationTable unfiltered =
        record_table(calibration, 20, {.min_signal = 1e30f}, blind);  // nobody votes
    const Residual u = measure(measurement_scene(calibration), unfiltered, 4, 1, 0.0f);
    std::printf("  without outlier rejection: worst %.3g rad\n", u.worst);
    EXPECT_GT(u.worst, 10 * r.worst);
  }
  CalibrationTable identity = table;
  const std::size_t n = identity.pixel_count();
  for (std::uint32_t j = 0; j <= identity.m; ++j)
    for (std::size_t p = 0; p < n; ++p) {
      identity.c_re[j * n + p] = 1.0f;
      identity.c_im[j * n + p] = 0.0f;
    }
  const Residual raw = measure(measurement_scene(calibration), identity, 1, 1, 0.0f);
  std::printf("  uncalibrated: worst %.3g rad\n", raw.worst);
  EXPECT_GT(raw.worst, 0.05);
}

TEST(SimCalibrationRoundTrip, SceneAsShippedIsCalibratedDownToTheNoise) {
  // Square waves through arccos n = 8, shot and read noise, 12-bit ADC. What remains after
  // calibration is the noise of 20 + 20 averaged takes and the arccos scheme's residual
  // harmonics (a range-dependent "wiggle" the Dirac at 0.30 m cannot calibrate).
  const sim::Scene calibration = calibration_scene(false);
  RecordSummary summary;
  const CalibrationTable table = record_table(calibration, 20, {}, summary);
  ASSERT_TRUE(table.validate().ok) << table.validate().summary();
  const Residual calibrated = measure(measurement_scene(calibration), table, 20, 1, 0.0f);
  const Residual smoothed = measure(measurement_scene(calibration), table, 20, 1, 0.6f);
  std::printf(
      "sim round trip (shipped sensor): %u of 20 calibration takes rejected, residual "
      "phase RMS %.3g rad (worst %.3g), with sigma 0.6 px smoothing RMS %.3g rad\n",
      summary.rejection.rejected_count, calibrated.rms, calibrated.worst, smoothed.rms);
  EXPECT_LT(calibrated.rms, 0.02);
  EXPECT_LT(smoothed.rms, calibrated.rms);
}

}  // namespace
}  // namespace tofpipe::calibration
