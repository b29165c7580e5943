#include "capture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/calibration/calibration_table.hpp"
#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/calibration/sim_setup.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/scene_loader.hpp"

namespace tofpipe::bench::detail {

sim::Scene configure(const sim::Scene& base, std::uint32_t m, double base_frequency_hz,
                     double exposure_scale) {
  sim::Scene scene = base;
  sim::CameraSpec& camera = scene.cameras.at(0);
  camera.capture.order = m;
  camera.capture.base_frequency_hz = base_frequency_hz;
  camera.capture.exposure_s *= exposure_scale;
  if (exposure_scale > 1) {
    camera.sensor.full_well_electrons *= exposure_scale;
    camera.sensor.adc_bits = 16;
    // 16 bits must still hold the full well above the black level.
    camera.sensor.conversion_gain_e_per_dn =
        std::max(camera.sensor.conversion_gain_e_per_dn,
                 camera.sensor.full_well_electrons / (65535.0 - camera.sensor.black_level_dn - 1));
  }
  const double quads = double(sim::default_quads(camera).size());
  const double busy_s = quads * (camera.capture.exposure_s + sim::kReadoutGapS);
  if (busy_s * camera.capture.frame_rate_hz > 1.0)
    camera.capture.frame_rate_hz = 1.0 / (busy_s * (1.0 + 1e-6));
  sim::validate_scene(scene);
  return scene;
}

namespace {

calibration::CalibrationTable record_table(const sim::Scene& scene, double exposure_scale,
                                           std::uint32_t takes, const char* source_dir) {
  // As `tofpipe calibrate` and `tofpipe evaluate` (calibration/sim_setup): the synthetic Dirac of
  // sim/scenes/calibration.yaml seen by the scene's camera, same fixed pattern.
  sim::Scene setup = calibration::make_calibration_setup(
      scene, 0, sim::load_scene(std::string(source_dir) + "/sim/scenes/calibration.yaml"));
  // The table's own noise is a per-pixel systematic error of every frame calibrated with it, so
  // it must stay below the frames' noise: above scale 1 the table is recorded at the scaled
  // exposure too (the full well grew with it, configure()), gaining √scale in SNR like the
  // frames; below scale 1 the Dirac's weight is raised by 1/scale so that the table keeps the
  // electrons of the scene's own exposure (a table is recorded once, at a good SNR).
  if (exposure_scale < 1) {
    for (auto& r : setup.synthetic_returns) r.weight /= exposure_scale;
    sim::validate_scene(setup);
  }
  calibration::SetupTakes rendered = calibration::render_setup_takes(setup, takes, 1000);
  calibration::CalibrationTable table = calibration::CalibrationTable::record(
      rendered.plan, rendered.takes, {.calibration_path_m = rendered.calibration_path_m});
  const calibration::TableReport report = table.validate();
  if (!report.ok) throw std::runtime_error("bench: calibration table: " + report.summary());
  return table;
}

}  // namespace

CalibratedFrames calibrate_frames(const sim::Scene& scene, const sim::Simulator* rendered,
                                  double exposure_scale, std::uint32_t calibration_takes,
                                  std::uint32_t frames, float smoothing_sigma_px,
                                  const char* source_dir) {
  const sim::CameraSpec& camera = scene.cameras.at(0);
  calibration::CalibrationTable table =
      record_table(scene, exposure_scale, calibration_takes, source_dir);
  sim::Simulator simulator(scene, {});
  if (rendered != nullptr)
    simulator.prepare_from(*rendered);
  else
    simulator.prepare();
  auto raw = std::make_unique<msgs::RawFrame>();
  auto truth = std::make_unique<msgs::GroundTruth>();
  simulator.frame(0, *raw, *truth);

  calibration::CalibrationConfig config;
  config.takes = camera.capture.takes;
  config.smoothing_sigma_px = smoothing_sigma_px;
  calibration::CalibrationPipeline pipeline;
  pipeline.prepare(config, std::move(table), std::span(raw->quads.data(), raw->quad_count),
                   camera.width, camera.height);

  CalibratedFrames out;
  out.zeroth_moment_gain = simulator.zeroth_moment_gain();
  auto pending = std::make_unique<msgs::MomentFrame>();
  auto first_truth = std::make_unique<msgs::GroundTruth>();
  bool first_take = true;
  std::uint64_t index = 0;
  while (out.moments.size() < frames) {
    simulator.frame(index++, *raw, *truth);
    if (first_take) *first_truth = *truth;
    first_take = false;
    const auto r = pipeline.push(*raw, *pending);
    if (r == calibration::PushResult::frame_ready) {
      out.moments.push_back(std::move(pending));
      out.truths.push_back(std::move(first_truth));
      pending = std::make_unique<msgs::MomentFrame>();
      first_truth = std::make_unique<msgs::GroundTruth>();
      first_take = true;
    } else if (r != calibration::PushResult::collecting) {
      throw std::runtime_error("bench: calibration rejected a frame of " + scene.name);
    }
    if (index > 1000ull * frames) throw std::runtime_error("bench: no frame from " + scene.name);
  }
  return out;
}

NoiseEstimate measure_noise(const msgs::MomentFrame& a, const msgs::MomentFrame& b,
                            const std::vector<std::uint8_t>& mask) {
  const std::uint32_t w = a.width, h = a.height, m = a.m;
  const std::size_t n = std::size_t(w) * h;
  std::vector<double> d1(n, 0.0);
  std::vector<double> sum(m + 1, 0.0);
  std::uint64_t count = 0;
  for (std::size_t p = 0; p < n; ++p) {
    if (!mask[p]) continue;
    ++count;
    for (std::uint32_t j = 1; j <= m; ++j) {
      const double dr = double(a.moments_re[j * n + p]) - b.moments_re[j * n + p];
      const double di = double(a.moments_im[j * n + p]) - b.moments_im[j * n + p];
      const double d2 = 0.5 * (dr * dr + di * di);
      sum[j] += d2;
      if (j == 1) d1[p] = d2;
    }
  }
  NoiseEstimate e;
  e.ratio.assign(m, 1.0);
  if (count == 0) return e;
  double total = 0;
  for (std::uint32_t j = 1; j <= m; ++j) total += sum[j];
  e.sigma = std::sqrt(total / double(count * m));
  for (std::uint32_t j = 1; j <= m; ++j)
    e.ratio[j - 1] = sum[j] > 0 ? std::sqrt(sum[1] / sum[j]) : 1.0;
  std::vector<double> snr;
  snr.reserve(count);
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x < w; ++x) {
      const std::size_t p = std::size_t(y) * w + x;
      if (!mask[p]) continue;
      double s = 0;
      int c = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int yy = int(y) + dy, xx = int(x) + dx;
          if (yy < 0 || xx < 0 || yy >= int(h) || xx >= int(w)) continue;
          const std::size_t q = std::size_t(yy) * w + std::size_t(xx);
          if (!mask[q]) continue;
          s += d1[q];
          ++c;
        }
      const double sigma1 = std::sqrt(s / c);
      const double amp = std::hypot(double(b.moments_re[n + p]), double(b.moments_im[n + p]));
      snr.push_back(sigma1 > 0 ? amp / sigma1 : 0.0);
    }
  std::nth_element(snr.begin(), snr.begin() + snr.size() / 2, snr.end());
  e.snr_median = snr[snr.size() / 2];
  return e;
}

}  // namespace tofpipe::bench::detail
