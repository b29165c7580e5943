// The calibration node's per-frame work end to end on synthetic ideal buckets (known h: one or
// three Diracs per pixel, ambient, per-pixel complex gains with phase offsets up to ±0.5 rad and
// gains 0.7–1.3): after calibrating with a table recorded from a Dirac at a known path (seed 000
// Sec. 4.2), the moments' phases equal the true ones within 1 mrad; outlier takes are rejected;
// saturated / zero-signal / indefinite pixels get their status and no NaN leaves; push()
// allocates nothing.
#include "tofpipe/calibration/calibration_pipeline.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "../../core/tests/allocation_counter.hpp"
#include "synthetic_buckets.hpp"

namespace tofpipe::calibration {
namespace {

using core::PixelStatus;
using testing::Cd;
using ::testing::HasSubstr;

constexpr std::uint32_t kW = 16, kH = 12, kM = 3;
constexpr double kBaseHz = 20e6;
constexpr double kCalibrationPathM = 0.6;

struct Sensor {
  std::vector<msgs::QuadSettings> quads;
  testing::SyntheticScene calibration{kW, kH};
  CalibrationTable table;
};

// Records the table the way `tofpipe calibrate` will: N takes of the calibration setup.
Sensor make_sensor(ZerothMoment zeroth, std::vector<double> phases = {}, std::uint32_t width = kW,
                   std::uint32_t height = kH) {
  Sensor s;
  s.calibration = testing::SyntheticScene(width, height);
  s.quads = testing::make_plan(kM, kBaseHz, zeroth, 0.9e6, phases);
  s.calibration.random_gains(2024, 0.5, 0.7, 1.3);
  for (std::size_t p = 0; p < s.calibration.pixels(); ++p) {
    s.calibration.returns[p] = {{kCalibrationPathM, 20000.0}};
    s.calibration.ambient[p] = 20000.0;
  }
  MomentDemodulator demodulator;
  demodulator.prepare(s.quads, width, height);
  auto raw = testing::make_raw();
  testing::render(s.calibration, s.quads, *raw);
  std::vector<DemodulatedFrame> takes(4);
  for (auto& t : takes) {
    t.allocate(width, height, kM);
    EXPECT_EQ(demodulator.demodulate(*raw, t), DemodulationResult::ok);
  }
  s.table = CalibrationTable::record(demodulator.plan(), takes,
                                     {.calibration_path_m = kCalibrationPathM});
  return s;
}

// A measurement scene seen through the same sensor gains.
testing::SyntheticScene make_scene(const Sensor& s, int diracs) {
  testing::SyntheticScene scene = s.calibration;
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    const double path = 2.0 + 0.11 * double(p);  // 2 .. 23 m
    scene.returns[p] = {{path, 16000.0}};
    if (diracs == 3)
      scene.returns[p] = {{path, 16000.0}, {path + 1.3, 8000.0}, {path + 3.1, 4000.0}};
    // Buckets a ± |g·b|/2 and the light-on quad a + |g_0|·Σw (|g| ≤ 1.3, Σw ≤ 28000) stay
    // inside 0..65535: no clipping.
    scene.ambient[p] = 20000.0 + 20.0 * double(p % 7);
  }
  return scene;
}

CalibrationConfig config_for(B0Mode b0, std::uint32_t takes = 2) {
  CalibrationConfig c;
  c.b0 = b0;
  c.takes = takes;
  c.smoothing_sigma_px = 0;  // every pixel sees a different path here
  return c;
}

struct Output {
  std::unique_ptr<msgs::MomentFrame> frame = std::make_unique<msgs::MomentFrame>();
  Cd b(std::uint32_t j, std::size_t p) const {
    const std::size_t n = std::size_t(frame->width) * frame->height;
    return {frame->moments_re[j * n + p], frame->moments_im[j * n + p]};
  }
  PixelStatus status(std::size_t p) const { return PixelStatus(frame->status[p]); }
};

// Runs `takes` pushes of the scene (slips per take [s]) and returns the output frame.
Output run(CalibrationPipeline& pipeline, const Sensor& s, const testing::SyntheticScene& scene,
           const std::vector<double>& slips) {
  Output out;
  auto raw = testing::make_raw();
  for (std::size_t t = 0; t < slips.size(); ++t) {
    testing::render(scene, s.quads, *raw, slips[t]);
    raw->header.sequence = 100 + t;
    const PushResult r = pipeline.push(*raw, *out.frame);
    EXPECT_EQ(r, t + 1 == slips.size() ? PushResult::frame_ready : PushResult::collecting);
  }
  return out;
}

double phase_error(Cd measured, Cd truth) {
  return std::abs(std::arg(measured / truth));
}

TEST(CalibrationRoundTrip, ResidualPhaseErrorBelowOneMilliradian) {
  struct Case {
    ZerothMoment zeroth;
    B0Mode b0;
    std::vector<double> phases;
  };
  const std::vector<Case> cases{
      {ZerothMoment::unmodulated, B0Mode::measured, {}},
      {ZerothMoment::low_frequency, B0Mode::measured, {}},
      {ZerothMoment::estimated, B0Mode::estimated, {}},
      {ZerothMoment::unmodulated, B0Mode::measured, {0.3, 1.1, 2.0, 3.7, 5.2}},  // separate quads
  };
  for (const auto& c : cases) {
    const Sensor s = make_sensor(c.zeroth, c.phases);
    for (int diracs : {1, 3}) {
      const auto scene = make_scene(s, diracs);
      CalibrationPipeline pipeline;
      pipeline.prepare(config_for(c.b0), s.table, s.quads, kW, kH);
      const Output out = run(pipeline, s, scene, {0, 0});
      EXPECT_EQ(out.frame->m, kM);
      EXPECT_EQ(out.frame->b0_source, c.b0 == B0Mode::estimated ? msgs::MomentFrame::B0_ESTIMATED
                                                                : msgs::MomentFrame::B0_MEASURED);
      EXPECT_EQ(out.frame->base_frequency_hz, kBaseHz);
      EXPECT_EQ(out.frame->header.sequence, 0u);
      double worst = 0, worst_gain = 0;
      for (std::size_t p = 0; p < scene.pixels(); ++p) {
        const auto st = out.status(p);
        EXPECT_TRUE(st == PixelStatus::ok || st == PixelStatus::biased) << int(st);
        // Brightness scale of the pixel after calibration (Sec. 4.2 keeps it): |g_ref|.
        const double scale = c.zeroth == ZerothMoment::estimated ? std::abs(scene.gain[p][1])
                                                                 : std::abs(scene.gain[p][0]);
        for (std::uint32_t j = 1; j <= kM; ++j) {
          const Cd truth = scene.moment(p, j * kBaseHz);
          worst = std::max(worst, phase_error(out.b(j, p), truth));
          // The whole moment, relative to b_0: phase and gain of every harmonic.
          const double b0_true = scene.moment(p, 0).real();
          worst_gain =
              std::max(worst_gain, std::abs(out.b(j, p) - scale * truth) / (scale * b0_true));
        }
        if (c.b0 == B0Mode::measured) {
          // b_0 = |g_0|·Σw, raised by biasing at most by ε·b_0-ish (Sec. 4.3, ε = 4e-3).
          const double b0 = scale * scene.moment(p, 0).real();
          EXPECT_NEAR(out.b(0, p).real(), b0, 0.01 * b0) << "pixel " << p;
        } else {
          EXPECT_GT(out.b(0, p).real(), 0.0);
        }
        EXPECT_EQ(out.b(0, p).imag(), 0.0);
      }
      EXPECT_LT(worst, 1e-3) << to_string(c.zeroth) << " diracs " << diracs;
      EXPECT_LT(worst_gain, 1e-3) << to_string(c.zeroth) << " diracs " << diracs;
      std::printf(
          "%s%s, %d Dirac(s): worst phase error %.3g rad, worst |b_j − b_j,true| / b_0 %.3g\n",
          std::string(to_string(c.zeroth)).c_str(), c.phases.empty() ? "" : " (5 phases)", diracs,
          worst, worst_gain);
    }
  }
}

TEST(CalibrationRoundTrip, WithoutCalibrationThePhaseErrorIsTheFixedPattern) {
  // The control: the same scene demodulated but not calibrated is off by the gains' phases
  // (up to 0.5 rad), so the test above really measures the calibration.
  const Sensor s = make_sensor(ZerothMoment::unmodulated);
  const auto scene = make_scene(s, 1);
  MomentDemodulator demodulator;
  demodulator.prepare(s.quads, kW, kH);
  auto raw = testing::make_raw();
  testing::render(scene, s.quads, *raw);
  DemodulatedFrame frame;
  frame.allocate(kW, kH, kM);
  ASSERT_EQ(demodulator.demodulate(*raw, frame), DemodulationResult::ok);
  double worst = 0;
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    const Cd b(frame.re[kW * kH + p], frame.im[kW * kH + p]);
    worst = std::max(worst, phase_error(b, scene.moment(p, kBaseHz)));
  }
  EXPECT_GT(worst, 0.3);
}

TEST(CalibrationPipeline, OutlierTakesAreRejectedAndTheAverageIsTheCleanOne) {
  const Sensor s = make_sensor(ZerothMoment::unmodulated);
  const auto scene = make_scene(s, 3);
  CalibrationPipeline glitched, clean;
  glitched.prepare(config_for(B0Mode::measured, 5), s.table, s.quads, kW, kH);
  clean.prepare(config_for(B0Mode::measured, 4), s.table, s.quads, kW, kH);
  // Take 2 slips by 1 ns (0.126 rad at 20 MHz; sim/sensor_model.hpp's glitch).
  const Output a = run(glitched, s, scene, {0, 0, 1e-9, 0, 0});
  const Output b = run(clean, s, scene, {0, 0, 0, 0});
  const auto& rejection = glitched.last_statistics().rejection;
  EXPECT_EQ(rejection.rejected_count, 1u);
  EXPECT_TRUE(rejection.rejected[2]);
  EXPECT_EQ(a.frame->header.sequence, 0u);
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    EXPECT_EQ(a.status(p), b.status(p));
    for (std::uint32_t j = 0; j <= kM; ++j) {
      EXPECT_NEAR(a.b(j, p).real(), b.b(j, p).real(), 1e-5 * std::abs(b.b(0, p)));
      EXPECT_NEAR(a.b(j, p).imag(), b.b(j, p).imag(), 1e-5 * std::abs(b.b(0, p)));
    }
  }
}

bool all_finite(const Output& out) {
  const std::size_t n = std::size_t(out.frame->width) * out.frame->height;
  for (std::size_t i = 0; i < (out.frame->m + 1) * n; ++i)
    if (!std::isfinite(out.frame->moments_re[i]) || !std::isfinite(out.frame->moments_im[i]))
      return false;
  return true;
}

TEST(CalibrationPipeline, SaturatedDarkAndIndefinitePixelsGetTheirStatusAndNoNaN) {
  const Sensor s = make_sensor(ZerothMoment::unmodulated);
  auto scene = make_scene(s, 1);
  scene.ambient[0] = 64000.0;  // buckets clip at 65535: saturated
  scene.returns[1] = {};       // no light: b_0 = 0
  scene.gain[2][0] *= 0.3;     // b_0 reads 30 % of the truth: B indefinite (Prop. 1)
  for (bool bias : {true, false}) {
    CalibrationConfig config = config_for(B0Mode::measured, 1);
    config.apply_bias = bias;
    CalibrationPipeline pipeline;
    pipeline.prepare(config, s.table, s.quads, kW, kH);
    const Output out = run(pipeline, s, scene, {0});
    EXPECT_TRUE(all_finite(out));
    EXPECT_EQ(out.status(0), PixelStatus::saturated);
    EXPECT_EQ(out.status(1), PixelStatus::no_signal);
    EXPECT_EQ(out.status(2), bias ? PixelStatus::biased : PixelStatus::invalid_measurement);
    if (bias) {
      // Biasing raised b_0 until λ_min(B) = ε·b_0 ≥ 0 (Sec. 4.3): at least the harmonics' |b_1|.
      EXPECT_GE(out.b(0, 2).real(), std::abs(out.b(1, 2)));
    }
    const auto& stats = pipeline.last_statistics();
    EXPECT_EQ(stats.count(PixelStatus::saturated), 1u);
    EXPECT_EQ(stats.count(PixelStatus::no_signal), 1u);
    std::uint32_t total = 0;
    for (auto c : stats.status_counts) total += c;
    EXPECT_EQ(total, kW * kH);
  }
}

TEST(CalibrationPipeline, SmoothingAConstantSceneChangesNothingAndSkipsSaturatedPixels) {
  Sensor s = make_sensor(ZerothMoment::unmodulated);
  testing::SyntheticScene scene = s.calibration;
  for (auto& g : scene.gain) g.fill(Cd(1.0, 0.0));  // a flat sensor so the field is constant
  s.calibration = scene;
  {
    MomentDemodulator demodulator;
    demodulator.prepare(s.quads, kW, kH);
    auto raw = testing::make_raw();
    testing::render(scene, s.quads, *raw);
    std::vector<DemodulatedFrame> takes(1);
    takes[0].allocate(kW, kH, kM);
    demodulator.demodulate(*raw, takes[0]);
    s.table = CalibrationTable::record(demodulator.plan(), takes,
                                       {.calibration_path_m = kCalibrationPathM});
  }
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    scene.returns[p] = {{7.0, 15000.0}, {9.5, 5000.0}};
    scene.ambient[p] = 16000.0;
  }
  scene.ambient[20] = 64000.0;  // saturated: excluded from the smoothing
  CalibrationConfig smooth = config_for(B0Mode::measured, 1), sharp = smooth;
  smooth.smoothing_sigma_px = 0.6f;
  CalibrationPipeline a, b;
  a.prepare(smooth, s.table, s.quads, kW, kH);
  b.prepare(sharp, s.table, s.quads, kW, kH);
  const Output oa = run(a, s, scene, {0});
  const Output ob = run(b, s, scene, {0});
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    if (p == 20) {
      EXPECT_EQ(oa.status(p), PixelStatus::saturated);
      continue;
    }
    for (std::uint32_t j = 0; j <= kM; ++j)
      EXPECT_LT(std::abs(oa.b(j, p) - ob.b(j, p)), 2e-4 * std::abs(ob.b(0, p))) << p;
  }
}

TEST(CalibrationPipeline, AnyNumberOfThreadsGivesTheSameBits) {
  for (const B0Mode b0 : {B0Mode::measured, B0Mode::estimated}) {
    const Sensor s = make_sensor(b0 == B0Mode::estimated ? ZerothMoment::estimated
                                                         : ZerothMoment::low_frequency);
    const auto scene = make_scene(s, 3);
    std::vector<Output> outputs;
    for (std::uint32_t threads : {1u, 2u, 3u, 12u}) {
      CalibrationConfig config = config_for(b0, 1);
      config.smoothing_sigma_px = 0.6f;
      config.threads = threads;
      CalibrationPipeline pipeline;
      pipeline.prepare(config, s.table, s.quads, kW, kH);
      outputs.push_back(run(pipeline, s, scene, {0}));
    }
    const std::size_t n = std::size_t(kW) * kH;
    std::size_t biased = 0;
    for (std::size_t p = 0; p < n; ++p) biased += outputs[0].status(p) == PixelStatus::biased;
    EXPECT_GT(biased, 0u);  // the band-parallel step really ran
    for (std::size_t k = 1; k < outputs.size(); ++k) {
      const auto& a = *outputs[0].frame;
      const auto& b = *outputs[k].frame;
      EXPECT_EQ(std::memcmp(a.status.data(), b.status.data(), n), 0) << k;
      EXPECT_EQ(std::memcmp(a.moments_re.data(), b.moments_re.data(), (kM + 1) * n * 4), 0) << k;
      EXPECT_EQ(std::memcmp(a.moments_im.data(), b.moments_im.data(), (kM + 1) * n * 4), 0) << k;
    }
  }
}

// The whole frame in row bands (demodulation, table, no-signal test, statuses, both smoothing
// passes, biasing, the last check and the statistics): the same bits for 1, 2 and 3 bands, on a
// frame whose width (19) puts the band borders off any vector alignment, with saturated, dark and
// indefinite pixels at and beside the borders, one glitched take of four, and the output frame's
// memory full of NaN before every push (a loaned sample holds anything).
TEST(CalibrationPipeline, TheWholeFrameIsTheSameBitsForAnyNumberOfBands) {
  constexpr std::uint32_t w = 19, h = 13;
  constexpr std::size_t n = std::size_t(w) * h;
  for (const B0Mode b0 : {B0Mode::measured, B0Mode::estimated}) {
    const Sensor s = make_sensor(
        b0 == B0Mode::estimated ? ZerothMoment::estimated : ZerothMoment::low_frequency, {}, w, h);
    auto scene = make_scene(s, 3);
    // Band borders: rows 6 (2 bands), 4 and 8 (3 bands).
    for (std::size_t p : {6 * w, 6 * w + 1, 4 * w + 18}) scene.ambient[p] = 64000.0;  // saturated
    for (std::size_t p : {4 * w, 8 * w - 1, 8 * w + 5}) scene.returns[p] = {};        // no light
    for (std::size_t p : {6 * w - 1, 6 * w + 2, 8 * w, 3 * w + 7})
      scene.gain[p][0] *= 0.3;  // b_0 reads 30 % of the truth: indefinite (Prop. 1)
    for (const std::uint32_t takes : {1u, 4u})
      for (const float sigma : {0.0f, 0.6f, 2.0f})  // 2 px: a halo (6 rows) over 1 band
        for (const bool bias : {true, false}) {
          std::vector<Output> outputs;
          std::vector<FrameStatistics> statistics;
          for (const std::uint32_t threads : {1u, 2u, 3u}) {
            CalibrationConfig config = config_for(b0, takes);
            config.smoothing_sigma_px = sigma;
            config.apply_bias = bias;
            config.threads = threads;
            CalibrationPipeline pipeline;
            pipeline.prepare(config, s.table, s.quads, w, h);
            Output out;
            auto raw = testing::make_raw();
            for (std::uint32_t t = 0; t < takes; ++t) {
              testing::render(scene, s.quads, *raw, t == 2 ? 1e-9 : 0.0);
              out.frame->moments_re.fill(std::numeric_limits<float>::quiet_NaN());
              out.frame->moments_im.fill(std::numeric_limits<float>::quiet_NaN());
              out.frame->status.fill(0xff);
              pipeline.push(*raw, *out.frame);
            }
            statistics.push_back(pipeline.last_statistics());
            outputs.push_back(std::move(out));
          }
          const std::string what = "b0 " + std::to_string(int(b0)) + " takes " +
                                   std::to_string(takes) + " sigma " + std::to_string(sigma) +
                                   " bias " + std::to_string(bias);
          const auto& a = *outputs[0].frame;
          ASSERT_TRUE(all_finite(outputs[0])) << what;
          // The statistics are the output's statuses, counted.
          std::array<std::uint32_t, 11> counts{};
          for (std::size_t p = 0; p < n; ++p) ++counts.at(a.status[p]);
          EXPECT_EQ(counts, statistics[0].status_counts) << what;
          EXPECT_EQ(statistics[0].count(PixelStatus::saturated), 3u) << what;
          // The band-parallel biasing really ran (an estimated b_0 is never indefinite; a 2 px
          // smoothing averages the four indefinite pixels with their positive-definite neighbours,
          // so in the measured-b_0 runs it may leave none to bias).
          if ((bias || b0 == B0Mode::measured) && (sigma < 1.0f || b0 == B0Mode::estimated)) {
            EXPECT_GT(
                statistics[0].count(bias ? PixelStatus::biased : PixelStatus::invalid_measurement),
                0u)
                << what;
          }
          if (takes == 4) {
            EXPECT_TRUE(statistics[0].rejection.rejected[2]) << what;
          }
          for (std::size_t k = 1; k < outputs.size(); ++k) {
            const auto& b = *outputs[k].frame;
            EXPECT_EQ(std::memcmp(a.status.data(), b.status.data(), n), 0) << what << " " << k;
            EXPECT_EQ(std::memcmp(a.moments_re.data(), b.moments_re.data(), (kM + 1) * n * 4), 0)
                << what << " " << k;
            EXPECT_EQ(std::memcmp(a.moments_im.data(), b.moments_im.data(), (kM + 1) * n * 4), 0)
                << what << " " << k;
            EXPECT_EQ(statistics[k].status_counts, statistics[0].status_counts) << what << " " << k;
            EXPECT_EQ(statistics[k].rejection.rejected, statistics[0].rejection.rejected) << what;
          }
        }
  }
}

TEST(CalibrationPipeline, PushAllocatesNothing) {
  const Sensor s = make_sensor(ZerothMoment::low_frequency);
  const auto scene = make_scene(s, 3);
  // One take (demodulated inside the frame's band pass) and three (demodulated per push).
  for (const std::uint32_t takes : {1u, 3u}) {
    CalibrationConfig config = config_for(B0Mode::measured, takes);
    config.smoothing_sigma_px = 0.6f;
    config.threads = 2;  // the band workers are started in prepare, not per frame
    CalibrationPipeline pipeline;
    pipeline.prepare(config, s.table, s.quads, kW, kH);
    auto raw = testing::make_raw();
    testing::render(scene, s.quads, *raw);
    auto out = std::make_unique<msgs::MomentFrame>();
    int frames = 0;
    g_allocations = 0;
    g_count_allocations = true;
    for (int t = 0; t < 9; ++t) frames += pipeline.push(*raw, *out) == PushResult::frame_ready;
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0) << takes;
    EXPECT_EQ(frames, int(9 / takes)) << takes;
    EXPECT_EQ(out->header.sequence, 9 / takes - 1) << takes;
  }
}

TEST(CalibrationPipeline, MismatchedFramesAreRefusedNotProcessed) {
  const Sensor s = make_sensor(ZerothMoment::unmodulated);
  CalibrationPipeline pipeline;
  pipeline.prepare(config_for(B0Mode::measured, 2), s.table, s.quads, kW, kH);
  auto raw = testing::make_raw();
  testing::render(make_scene(s, 1), s.quads, *raw);
  auto out = std::make_unique<msgs::MomentFrame>();
  raw->quads[3].phase_rad += 0.2;
  EXPECT_EQ(pipeline.push(*raw, *out), PushResult::plan_mismatch);
  raw->quads[3].phase_rad -= 0.2;
  raw->height = kH - 1;
  EXPECT_EQ(pipeline.push(*raw, *out), PushResult::size_mismatch);
  raw->height = kH;
  EXPECT_EQ(pipeline.push(*raw, *out), PushResult::collecting);
  EXPECT_EQ(pipeline.push(*raw, *out), PushResult::frame_ready);
}

TEST(CalibrationPipeline, PrepareRejectsBadConfigurationsClearly) {
  const Sensor s = make_sensor(ZerothMoment::unmodulated);
  const auto error = [&](CalibrationConfig c, const CalibrationTable& table,
                         const std::vector<msgs::QuadSettings>& quads) -> std::string {
    try {
      CalibrationPipeline p;
      p.prepare(c, table, quads, kW, kH);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  };
  CalibrationConfig c = config_for(B0Mode::measured);
  c.takes = 0;
  EXPECT_THAT(error(c, s.table, s.quads), HasSubstr("takes 0 outside 1..64"));
  c = config_for(B0Mode::measured);
  c.threads = 0;
  EXPECT_THAT(error(c, s.table, s.quads), HasSubstr("threads 0 outside 1..16"));
  c = config_for(B0Mode::measured);
  c.smoothing_sigma_px = -1;
  EXPECT_THAT(error(c, s.table, s.quads), HasSubstr("smoothing_sigma_px -1"));
  c = config_for(B0Mode::measured);
  c.m = 4;
  EXPECT_THAT(error(c, s.table, s.quads), HasSubstr("m 4 but the capture plan measures only 3"));
  EXPECT_THAT(error(config_for(B0Mode::measured), s.table,
                    testing::make_plan(kM, kBaseHz, ZerothMoment::estimated)),
              HasSubstr("b0 mode 'measured' but the capture plan has no frequency_index-0 quads"));
  CalibrationTable dead = s.table;
  dead.c_re[kW * kH + 7] = dead.c_im[kW * kH + 7] = 0;
  EXPECT_THAT(error(config_for(B0Mode::measured), dead, s.quads),
              HasSubstr("pixel (7, 0): |c1| = 0"));
  // A table with fewer pixels than the sensor.
  CalibrationTable other = make_sensor(ZerothMoment::unmodulated).table;
  other.width = kW / 2;
  EXPECT_THAT(error(config_for(B0Mode::measured), other, s.quads),
              HasSubstr("calibration table is 8×12, sensor is 16×12"));
  // Using fewer harmonics than measured is fine.
  c = config_for(B0Mode::measured);
  c.m = 2;
  CalibrationPipeline p;
  p.prepare(c, s.table, s.quads, kW, kH);
  EXPECT_EQ(p.output_order(), 2u);
}

}  // namespace
}  // namespace tofpipe::calibration
