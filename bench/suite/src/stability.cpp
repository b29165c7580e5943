// Two-return stability maps (issue 6 §2, docs/bench.md "Stability maps"): a W×H frame of
// identical synthetic pixels (sim synthetic_returns: every pixel sees the same two Diracs) is one
// cell, each pixel one trial with its own noise; the sensor model (shot and read noise, the
// template scene's waveforms), the calibration pipeline (no spatial smoothing: trials stay
// independent) and each method's RangePipeline run as in the sweep.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <thread>
#include <tuple>

#include "capture.hpp"
#include "tofpipe/bench/runner.hpp"
#include "tofpipe/core/baselines.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/range/range_pipeline.hpp"
#include "tofpipe/sim/scene_loader.hpp"

namespace tofpipe::bench {
namespace {

constexpr double kSuccessM = 0.01;          // success: first-return error < 1 cm
constexpr double kPilotSeparationM = 0.75;  // [m] separation of the exposure pilot

bool valid_output(std::uint8_t status, std::uint8_t returns) {
  return returns > 0 && (status == std::uint8_t(core::PixelStatus::ok) ||
                         status == std::uint8_t(core::PixelStatus::biased) ||
                         status == std::uint8_t(core::PixelStatus::merged_returns));
}

// Both returns within 1 cm: some reported return near each true one (distinct returns).
bool both_found(const float* ranges, const float* weights, int count, double t1, double t2,
                float relative_threshold) {
  float strongest = 0;
  for (int k = 0; k < count; ++k) strongest = std::max(strongest, weights[k]);
  int near1 = -1;
  for (int k = 0; k < count; ++k)
    if (weights[k] >= relative_threshold * strongest && std::abs(ranges[k] - t1) < kSuccessM) {
      near1 = k;
      break;
    }
  if (near1 < 0) return false;
  for (int k = 0; k < count; ++k)
    if (k != near1 && weights[k] >= relative_threshold * strongest &&
        std::abs(ranges[k] - t2) < kSuccessM)
      return true;
  return false;
}

}  // namespace

std::vector<StabilityRow> run_stability(const Suite& suite, const RunOptions& options,
                                        const std::function<void()>& cell_done) {
  const StabilityStudy& st = suite.stability;
  std::vector<StabilityRow> rows;
  sim::Scene base = sim::load_scene(st.template_scene);
  sim::CameraSpec& camera = base.cameras.at(0);
  camera.width = st.trials_width;
  camera.height = st.trials_height;
  camera.capture.takes = 1;
  if (suite.limits.enabled) {
    camera.limits.light_min_hz = suite.limits.light_min_hz;
    camera.limits.light_max_hz = suite.limits.light_max_hz;
    camera.limits.sensor_max_hz = suite.limits.sensor_max_hz;
  }
  const std::uint32_t threads =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t n = std::size_t(st.trials_width) * st.trials_height;
  const std::vector<std::uint8_t> all(n, 1);
  auto out = std::make_unique<msgs::RangeFrame>();

  for (std::uint32_t m : st.m) {
    const double f = suite.frequencies.at(m).front();
    auto scene_for = [&](double separation, double strength) {
      sim::Scene s = base;
      s.synthetic_returns.clear();
      s.synthetic_returns.push_back({.path_length_m = st.first_path_m, .weight = st.first_weight});
      // Range separation → optical path difference 2·separation (there and back).
      s.synthetic_returns.push_back({.path_length_m = st.first_path_m + 2 * separation,
                                     .weight = st.first_weight * strength});
      return s;
    };
    // SNR of a cell: a₁/σ₁, a₁ = the first return's calibrated amplitude = b₀ · w₁/(w₁ + w₂).
    auto cell_snr = [&](const detail::CalibratedFrames& fr, double strength) {
      const detail::NoiseEstimate e = detail::measure_noise(*fr.moments[0], *fr.moments[1], all);
      double b0 = 0;
      for (std::size_t p = 0; p < n; ++p) b0 += fr.moments[1]->moments_re[p];
      b0 /= double(n);
      // σ₁ itself: the mean d²₁ (ratio ρ_j = σ₁/σ_j → σ₁² = mean_j σ_j² · m / Σ_j ρ_j⁻²).
      double inv = 0;
      for (double r : e.ratio) inv += 1.0 / (r * r);
      const double s1 = e.sigma * std::sqrt(double(e.ratio.size()) / inv);
      return s1 > 0 ? b0 / (1.0 + strength) / s1 : 0.0;
    };
    std::map<std::pair<double, double>, double> scale_for;  // (strength, snr) → exposure scale
    auto find_scale = [&](double strength, double snr) {
      const auto key = std::make_pair(strength, snr);
      if (auto it = scale_for.find(key); it != scale_for.end()) return it->second;
      double scale = 1;
      // Pilot at a fixed separation (the electrons, hence the scale, do not depend on it), so a
      // cell's result does not depend on which other cells the suite lists.
      const sim::Scene pilot = scene_for(kPilotSeparationM, strength);
      for (int iteration = 0; iteration < 4; ++iteration) {
        const sim::Scene cfg = detail::configure(pilot, m, f, scale);
        const auto fr = detail::calibrate_frames(cfg, nullptr, scale, suite.calibration_takes, 2,
                                                 0.0f, options.source_dir.c_str());
        const double achieved = cell_snr(fr, strength);
        if (!(achieved > 0)) break;
        if (std::abs(achieved / snr - 1.0) < 0.05) break;
        scale *= std::pow(snr / achieved, 2.0);
      }
      scale_for[key] = scale;
      return scale;
    };

    auto run_cell = [&](const std::string& map, double separation, double snr, double strength) {
      const double scale = find_scale(strength, snr);
      const sim::Scene cfg = detail::configure(scene_for(separation, strength), m, f, scale);
      const auto fr = detail::calibrate_frames(cfg, nullptr, scale, suite.calibration_takes, 2,
                                               0.0f, options.source_dir.c_str());
      const detail::NoiseEstimate noise =
          detail::measure_noise(*fr.moments[0], *fr.moments[1], all);
      const double achieved = cell_snr(fr, strength);
      const msgs::MomentFrame& mf = *fr.moments[1];
      const msgs::GroundTruth& gt = *fr.truths[1];
      const double meters_per_radian =
          core::kSpeedOfLight / (4 * std::numbers::pi * mf.base_frequency_hz);
      for (core::Method method : st.methods) {
        if (method == core::Method::two_dirac && m < 4) continue;
        range::RangeConfig config;
        config.method = method;
        config.threads = threads;
        config.intrinsics = range::intrinsics_from_fov(cfg.cameras[0].width, cfg.cameras[0].height,
                                                       cfg.cameras[0].intrinsics.fov_deg);
        config.solver.noise_sigma = noise.sigma / std::numbers::sqrt2;
        range::RangePipeline pipeline;
        pipeline.prepare(config, cfg.cameras[0].width, cfg.cameras[0].height, m,
                         mf.base_frequency_hz);
        pipeline.process(mf, *out, nullptr);
        std::uint32_t ok = 0, both = 0;
        const bool reports_two =
            method == core::Method::pisarenko || method == core::Method::two_dirac;
        for (std::size_t p = 0; p < n; ++p) {
          const double t1 = gt.range_m[p];
          const double t2 = gt.returns_range_m[n + p];
          if (valid_output(out->status[p], out->return_count[p]) &&
              std::abs(out->range_m[p] - t1) < kSuccessM)
            ++ok;
          if (!reports_two) continue;
          std::array<core::Complex<float>, core::kMaxSize> b{};
          for (std::uint32_t j = 0; j <= m; ++j)
            b[j] = {mf.moments_re[j * n + p], j == 0 ? 0.0f : mf.moments_im[j * n + p]};
          const std::span<const core::Complex<float>> pixel(b.data(), m + 1);
          std::array<float, core::kMaxOrder> ranges{}, weights{};
          int count = 0;
          if (method == core::Method::pisarenko) {
            const auto fit = core::pisarenko<float>(pixel, {});
            count = fit.count;
            for (int k = 0; k < count; ++k)
              ranges[k] = float(fit.phase[k] * meters_per_radian), weights[k] = fit.weight[k];
          } else {
            const auto fit = core::two_dirac_fit<float>(pixel, mf.base_frequency_hz);
            count = fit.returns;
            for (int k = 0; k < count; ++k)
              ranges[k] = float(fit.phase[k] * meters_per_radian), weights[k] = fit.weight[k];
          }
          both += both_found(ranges.data(), weights.data(), count, t1, t2,
                             config.solver.relative_threshold);
        }
        StabilityRow row;
        row.map = map;
        row.method = std::string(core::to_string(method));
        row.m = m;
        row.base_frequency_hz = mf.base_frequency_hz;
        row.separation_m = separation;
        row.snr = snr;
        row.relative_strength = strength;
        row.trials = std::uint32_t(n);
        row.success_rate = double(ok) / double(n);
        if (reports_two) row.success_rate_both = double(both) / double(n);
        row.snr_measured = achieved;
        rows.push_back(row);
      }
      if (options.log) {
        char line[200];
        std::snprintf(line, sizeof line,
                      "stability %s m=%u separation %.3g m, snr %.4g (measured %.4g, exposure x "
                      "%.4g), strength %.3g",
                      map.c_str(), m, separation, snr, achieved, scale, strength);
        options.log(line);
      }
      if (cell_done) cell_done();
    };
    for (double snr : st.snr)
      for (double sep : st.separation_m) run_cell("separation_snr", sep, snr, st.snr_map_strength);
    for (double strength : st.strength)
      for (double sep : st.separation_m)
        run_cell("strength_separation", sep, st.strength_map_snr, strength);
  }
  return rows;
}

}  // namespace tofpipe::bench
