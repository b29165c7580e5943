#include "tofpipe/range/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <ctime>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/calibration/calibration_table.hpp"
#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/calibration/sim_setup.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/range/range_pipeline.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/simulator.hpp"

#ifndef TOFPIPE_SOURCE_DIR
#define TOFPIPE_SOURCE_DIR "."
#endif

namespace tofpipe::range {

ErrorStatistics error_statistics(std::span<const float> errors) {
  ErrorStatistics s;
  s.pixels = errors.size();
  if (errors.empty()) return s;
  double sum = 0, sum2 = 0;
  std::uint64_t c1 = 0, c2 = 0, c5 = 0, c10 = 0;
  for (float e : errors) {
    sum += e;
    sum2 += double(e) * e;
    c1 += e <= 0.01f;
    c2 += e <= 0.02f;
    c5 += e <= 0.05f;
    c10 += e > 0.10f;
  }
  const double n = double(errors.size());
  s.mae_m = sum / n;
  s.rmse_m = std::sqrt(sum2 / n);
  s.within_1cm = double(c1) / n;
  s.within_2cm = double(c2) / n;
  s.within_5cm = double(c5) / n;
  s.outlier_rate = double(c10) / n;
  std::vector<float> sorted(errors.begin(), errors.end());
  std::sort(sorted.begin(), sorted.end());
  const std::size_t k = sorted.size() / 2;
  s.median_m = sorted.size() % 2 ? sorted[k] : 0.5 * (double(sorted[k - 1]) + sorted[k]);
  return s;
}
namespace {
// CPU time of the calling thread [s] (process() runs on it; with threads = 1 that is all of it).
double thread_cpu_seconds() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
}  // namespace
namespace {

constexpr core::Method kAllMethods[] = {core::Method::naive,     core::Method::two_frequency,
                                        core::Method::two_dirac, core::Method::mese,
                                        core::Method::pisarenko, core::Method::adaptive};

void say(const EvaluationOptions& o, const std::string& line) {
  if (o.progress) o.progress(line);
}

// The scene's camera 0 with the evaluation's overrides.
void apply_overrides(sim::CameraSpec& camera, const EvaluationOptions& o) {
  if (o.width != 0) camera.width = o.width;
  if (o.height != 0) camera.height = o.height;
  if (o.m != 0) camera.capture.order = o.m;
  if (o.base_frequency_hz != 0) camera.capture.base_frequency_hz = o.base_frequency_hz;
  if (o.takes != 0) camera.capture.takes = o.takes;
  camera.sensor.shot_noise = o.shot_noise;
}

calibration::CalibrationTable record_table(const sim::Scene& scene, std::uint32_t takes) {
  // sim/scenes/calibration.yaml: one Dirac per pixel at L_cal, seen by the scene's camera (the
  // same fixed pattern), as `tofpipe calibrate` records it (calibration/sim_setup).
  const sim::Scene setup = calibration::make_calibration_setup(
      scene, 0, sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/calibration.yaml"));
  calibration::SetupTakes rendered = calibration::render_setup_takes(setup, takes, 1000);
  calibration::CalibrationTable table = calibration::CalibrationTable::record(
      rendered.plan, rendered.takes, {.calibration_path_m = rendered.calibration_path_m});
  const calibration::TableReport report = table.validate();
  if (!report.ok) throw std::runtime_error("evaluate: calibration table: " + report.summary());
  return table;
}

struct Accumulator {
  std::vector<float> errors;
  std::uint64_t total = 0;  // pixels of the set
  void add_pixel() { ++total; }
  ErrorStatistics finish() {
    ErrorStatistics s = error_statistics(errors);
    s.flagged = total == 0 ? 0.0 : 1.0 - double(errors.size()) / double(total);
    return s;
  }
};

bool valid_output(std::uint8_t status, std::uint8_t returns) {
  return returns > 0 && (status == std::uint8_t(core::PixelStatus::ok) ||
                         status == std::uint8_t(core::PixelStatus::biased) ||
                         status == std::uint8_t(core::PixelStatus::merged_returns));
}

}  // namespace

EvaluationResult evaluate(const EvaluationOptions& options) {
  if (options.frames == 0) throw std::invalid_argument("evaluate: frames = 0: must be >= 1");
  sim::Scene scene;
  try {
    scene = sim::load_scene(options.scene_path);
  } catch (const sim::SceneError& e) {
    throw std::invalid_argument(e.what());  // a bad scene is a usage error (exit 2)
  }
  if (scene.cameras.empty())
    throw std::invalid_argument("evaluate: " + options.scene_path + ": no camera");
  apply_overrides(scene.cameras.at(0), options);
  sim::validate_scene(scene);
  const sim::CameraSpec& camera = scene.cameras.at(0);
  const std::uint32_t width = camera.width, height = camera.height;
  const std::size_t n = std::size_t(width) * height;

  say(options, "recording the calibration table (" + std::to_string(options.calibration_takes) +
                   " takes of sim/scenes/calibration.yaml with " + scene.name + "'s camera)");
  calibration::CalibrationTable table = record_table(scene, options.calibration_takes);

  say(options, "rendering " + scene.name);
  sim::Simulator simulator(scene, {});
  simulator.prepare();
  auto raw = std::make_unique<msgs::RawFrame>();
  auto truth = std::make_unique<msgs::GroundTruth>();
  auto first_truth = std::make_unique<msgs::GroundTruth>();
  simulator.frame(0, *raw, *truth);

  calibration::CalibrationConfig cal_config;
  cal_config.takes = camera.capture.takes;
  cal_config.smoothing_sigma_px = options.smoothing_sigma_px;
  // The no-signal test's noise model: the scene camera's sensor (docs/calibration.md).
  cal_config.conversion_gain_e_per_dn = float(camera.sensor.conversion_gain_e_per_dn);
  cal_config.read_noise_electrons = float(camera.sensor.read_noise_electrons);
  cal_config.black_level_dn = float(camera.sensor.black_level_dn);
  calibration::CalibrationPipeline cal;
  cal.prepare(cal_config, std::move(table), std::span(raw->quads.data(), raw->quad_count), width,
              height);

  // Calibrated frames (all methods see the same ones), plus one more for the noise estimate.
  const std::uint32_t extra = options.noise_sigma > 0 ? 0 : 1;
  std::vector<std::unique_ptr<msgs::MomentFrame>> moments;
  std::vector<std::unique_ptr<msgs::GroundTruth>> truths;
  std::uint64_t index = 0;
  auto pending = std::make_unique<msgs::MomentFrame>();
  bool first_take = true;
  while (moments.size() < options.frames + extra) {
    simulator.frame(index++, *raw, *truth);
    if (first_take) *first_truth = *truth;
    const auto r = cal.push(*raw, *pending);
    first_take = false;
    if (r == calibration::PushResult::frame_ready) {
      moments.push_back(std::move(pending));
      pending = std::make_unique<msgs::MomentFrame>();
      truths.push_back(std::make_unique<msgs::GroundTruth>(*first_truth));
      first_take = true;
      say(options, "calibrated frame " + std::to_string(moments.size()));
    } else if (r != calibration::PushResult::collecting) {
      throw std::runtime_error("evaluate: calibration rejected a frame of " + scene.name);
    }
  }
  const std::uint32_t m = moments.front()->m;
  const double f = moments.front()->base_frequency_hz;

  EvaluationResult result;
  result.scene = scene.name;
  result.width = width;
  result.height = height;
  result.m = m;
  if (options.adaptive_max_sparse_returns > m)
    throw std::invalid_argument("evaluate: adaptive_max_sparse_returns (--max-sparse-returns) = " +
                                std::to_string(options.adaptive_max_sparse_returns) +
                                " exceeds m = " + std::to_string(m));
  result.frames = options.frames;
  result.takes = camera.capture.takes;
  result.base_frequency_hz = f;

  // Scene and multipath pixels (static truth; the first frame's).
  std::vector<std::uint8_t> scene_pixel(n), multipath(n);
  for (std::size_t p = 0; p < n; ++p) {
    const msgs::GroundTruth& gt = *truths.front();
    scene_pixel[p] = gt.return_count[p] > 0 && gt.range_m[p] > 0 && gt.direct[p] > 0;
    multipath[p] = scene_pixel[p] && gt.indirect[p] > options.multipath_ratio * gt.direct[p];
    result.scene_pixels += scene_pixel[p];
    result.multipath_pixels += multipath[p];
  }

  // Noise σ of one complex moment (units of the calibrated b): two independent output frames of
  // a static scene differ by n₁ − n₂, E|n₁ − n₂|² = 2σ²; mean over scene pixels and j = 1..m.
  double sigma = options.noise_sigma;
  if (sigma <= 0) {
    const auto& a = *moments[0];
    const auto& b = *moments[1];
    double sum = 0;
    std::uint64_t count = 0;
    for (std::size_t p = 0; p < n; ++p) {
      if (!scene_pixel[p]) continue;
      for (std::uint32_t j = 1; j <= m; ++j) {
        const double dr = a.moments_re[j * n + p] - b.moments_re[j * n + p];
        const double di = a.moments_im[j * n + p] - b.moments_im[j * n + p];
        sum += dr * dr + di * di;
        ++count;
      }
    }
    sigma = count == 0 ? 1e-2 : std::sqrt(sum / (2.0 * double(count)));
    moments.erase(moments.begin());
    truths.erase(truths.begin());
  }
  result.noise_sigma = sigma;

  // Calibration residual: phase of b_1 against the truth's single-return pixels.
  {
    double sum2 = 0;
    std::uint64_t count = 0;
    const auto& mf = *moments.front();
    const msgs::GroundTruth& gt = *truths.front();  // (the noise frame may have been dropped)
    for (std::size_t p = 0; p < n; ++p) {
      if (!scene_pixel[p] || gt.return_count[p] != 1 || multipath[p]) continue;
      const double phase = core::kTwoPi * f * 2.0 * gt.range_m[p] / core::kSpeedOfLight;
      const std::complex<double> b1(mf.moments_re[n + p], mf.moments_im[n + p]);
      const double e = std::arg(b1 * std::polar(1.0, -phase));
      sum2 += e * e;
      ++count;
    }
    result.calibration_residual_rad = count == 0 ? 0.0 : std::sqrt(sum2 / double(count));
  }

  const std::vector<core::Method> methods =
      options.methods.empty()
          ? std::vector<core::Method>(std::begin(kAllMethods), std::end(kAllMethods))
          : options.methods;
  auto out = std::make_unique<msgs::RangeFrame>();
  for (core::Method method : methods) {
    RangeConfig config;
    config.method = method;
    config.threads = options.threads;
    config.intrinsics = intrinsics_from_fov(width, height, camera.intrinsics.fov_deg);
    if (camera.intrinsics.fx > 0)
      config.intrinsics = {camera.intrinsics.fx,
                           camera.intrinsics.fy > 0 ? camera.intrinsics.fy : camera.intrinsics.fx,
                           config.intrinsics.cx, config.intrinsics.cy};
    config.compute_range_interval = false;                    // not evaluated here
    config.solver.noise_sigma = sigma / std::numbers::sqrt2;  // BatchParams: per real part
    config.solver.relative_threshold = options.relative_threshold;
    config.adaptive_max_sparse_returns = options.adaptive_max_sparse_returns;
    if (method == core::Method::two_dirac && m < 4) {
      say(options, "two_dirac needs m >= 4: skipped at m = " + std::to_string(m));
      continue;
    }
    RangePipeline pipeline;
    pipeline.prepare(config, width, height, m, f);
    if (method == core::Method::adaptive)
      result.adaptive_max_sparse_returns = pipeline.adaptive_max_sparse_returns();
    Accumulator all, multi;
    double seconds = 0, cpu_seconds = 0;
    double share_error = 0, share_estimate = 0, share_truth = 0;
    std::uint64_t share_pixels = 0;
    for (std::size_t i = 0; i < moments.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_seconds();
      pipeline.process(*moments[i], *out, nullptr);
      cpu_seconds += thread_cpu_seconds() - c0;
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const msgs::GroundTruth& t = *truths[i];
      for (std::size_t p = 0; p < n; ++p) {
        if (!scene_pixel[p]) continue;
        all.add_pixel();
        if (multipath[p]) multi.add_pixel();
        if (!valid_output(out->status[p], out->return_count[p])) continue;
        const float e = std::abs(out->range_m[p] - t.range_m[p]);
        all.errors.push_back(e);
        if (multipath[p]) multi.errors.push_back(e);
        const double b0 = moments[i]->moments_re[p];
        const double light = double(t.direct[p]) + double(t.indirect[p]);
        if (b0 > 0 && light > 0 && std::isfinite(out->direct[p])) {
          const double estimate = out->direct[p] / b0, truth = t.direct[p] / light;
          share_error += std::abs(estimate - truth);
          share_estimate += estimate;
          share_truth += truth;
          ++share_pixels;
        }
      }
    }
    MethodEvaluation me;
    me.method = method;
    me.all = all.finish();
    me.multipath = multi.finish();
    me.process_ms = 1e3 * seconds / double(moments.size());
    me.process_cpu_ms = 1e3 * cpu_seconds / double(moments.size());
    if (share_pixels > 0) {
      me.direct_share_mae = share_error / double(share_pixels);
      me.direct_share_mean = share_estimate / double(share_pixels);
      me.direct_share_truth = share_truth / double(share_pixels);
    }
    result.methods.push_back(me);
    say(options, std::string(core::to_string(method)) + ": MAE " +
                     std::to_string(me.all.mae_m * 100) + " cm");
  }
  return result;
}

namespace {
std::string row(const char* method, const char* set, const ErrorStatistics& s) {
  char line[256];
  std::snprintf(line, sizeof line,
                "%-14s %-9s %8llu %8.2f %8.2f %8.2f %6.1f %6.1f %6.1f %7.2f %7.2f\n", method, set,
                static_cast<unsigned long long>(s.pixels), s.mae_m * 100, s.median_m * 100,
                s.rmse_m * 100, s.within_1cm * 100, s.within_2cm * 100, s.within_5cm * 100,
                s.outlier_rate * 100, s.flagged * 100);
  return line;
}

std::string json_stats(const ErrorStatistics& s) {
  char text[512];
  std::snprintf(text, sizeof text,
                "{\"pixels\": %llu, \"mae_m\": %.6g, \"median_m\": %.6g, \"rmse_m\": %.6g, "
                "\"within_1cm\": %.6g, \"within_2cm\": %.6g, \"within_5cm\": %.6g, "
                "\"outlier_rate\": %.6g, \"flagged\": %.6g}",
                static_cast<unsigned long long>(s.pixels), s.mae_m, s.median_m, s.rmse_m,
                s.within_1cm, s.within_2cm, s.within_5cm, s.outlier_rate, s.flagged);
  return text;
}
}  // namespace

std::string format_table(const EvaluationResult& r) {
  char head[512];
  std::snprintf(head, sizeof head,
                "scene %s, %ux%u, m = %u at %.4g MHz, %u frames of %u takes, noise sigma %.4g, "
                "calibration residual %.3g rad, adaptive K_max %u\n"
                "scene pixels %llu, multipath pixels %llu (indirect/direct > 5 %%)\n"
                "%-14s %-9s %8s %8s %8s %8s %6s %6s %6s %7s %7s\n",
                r.scene.c_str(), r.width, r.height, r.m, r.base_frequency_hz * 1e-6, r.frames,
                r.takes, r.noise_sigma, r.calibration_residual_rad, r.adaptive_max_sparse_returns,
                static_cast<unsigned long long>(r.scene_pixels),
                static_cast<unsigned long long>(r.multipath_pixels), "method", "pixels", "valid",
                "MAE cm", "med cm", "RMSE cm", "<1cm%", "<2cm%", "<5cm%", ">10cm%", "flag%");
  std::string text = head;
  for (const auto& me : r.methods) {
    const std::string name(core::to_string(me.method));
    text += row(name.c_str(), "all", me.all);
    text += row("", "multipath", me.multipath);
  }
  text += "direct share (direct / b0 against the truth's direct / (direct + indirect)):\n";
  for (const auto& me : r.methods) {
    char line[160];
    std::snprintf(line, sizeof line, "%-14s MAE %.3f, mean %.3f (truth %.3f)\n",
                  std::string(core::to_string(me.method)).c_str(), me.direct_share_mae,
                  me.direct_share_mean, me.direct_share_truth);
    text += line;
  }
  return text;
}

std::string format_json(const EvaluationResult& r) {
  char head[512];
  std::snprintf(head, sizeof head,
                "{\"scene\": \"%s\", \"width\": %u, \"height\": %u, \"m\": %u, "
                "\"base_frequency_hz\": %.9g, \"frames\": %u, \"takes\": %u, "
                "\"noise_sigma\": %.6g, \"calibration_residual_rad\": %.6g, "
                "\"adaptive_max_sparse_returns\": %u, \"scene_pixels\": %llu, "
                "\"multipath_pixels\": %llu, \"methods\": [",
                r.scene.c_str(), r.width, r.height, r.m, r.base_frequency_hz, r.frames, r.takes,
                r.noise_sigma, r.calibration_residual_rad, r.adaptive_max_sparse_returns,
                static_cast<unsigned long long>(r.scene_pixels),
                static_cast<unsigned long long>(r.multipath_pixels));
  std::string text = head;
  for (std::size_t i = 0; i < r.methods.size(); ++i) {
    const auto& me = r.methods[i];
    char ms[64], cpu[64], share[160];
    std::snprintf(ms, sizeof ms, "%.4g", me.process_ms);
    std::snprintf(cpu, sizeof cpu, "%.4g", me.process_cpu_ms);
    std::snprintf(share, sizeof share,
                  ", \"direct_share_mae\": %.6g, \"direct_share_mean\": %.6g, "
                  "\"direct_share_truth\": %.6g",
                  me.direct_share_mae, me.direct_share_mean, me.direct_share_truth);
    text += std::string(i ? ", " : "") + "{\"method\": \"" +
            std::string(core::to_string(me.method)) + "\", \"process_ms\": " + ms +
            ", \"process_cpu_ms\": " + cpu + share + ", \"all\": " + json_stats(me.all) +
            ", \"multipath\": " + json_stats(me.multipath) + "}";
  }
  return text + "]}\n";
}

}  // namespace tofpipe::range
