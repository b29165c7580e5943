#include "tofpipe/bench/runner.hpp"

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <thread>

#include "capture.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/model_selection.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/range/range_pipeline.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/transient.hpp"

namespace tofpipe::bench {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr int kCdfGrid = 256;  // equispaced phases of the Kolmogorov distance (plus every atom)

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

bool valid_output(std::uint8_t status, std::uint8_t returns) {
  // As tofpipe evaluate (range/evaluation.hpp): a return and status ok / biased / merged_returns.
  return returns > 0 && (status == std::uint8_t(core::PixelStatus::ok) ||
                         status == std::uint8_t(core::PixelStatus::biased) ||
                         status == std::uint8_t(core::PixelStatus::merged_returns));
}

bool transient_method(core::Method m) {
  return m == core::Method::mese || m == core::Method::pisarenko || m == core::Method::adaptive;
}

// A scene loaded with the suite's overrides and rendered once (static scenes: every m, f and
// exposure reuses the render through Simulator::prepare_from).
struct PreparedScene {
  sim::Scene scene;
  std::unique_ptr<sim::Simulator> rendered;
  std::vector<std::uint8_t> own_light;  // lights driven by camera 0 (the truth transient's)
};

PreparedScene prepare_scene(const Suite& suite, const SuiteScene& entry) {
  PreparedScene p;
  try {
    p.scene = sim::load_scene(entry.path);
  } catch (const std::exception& e) {
    throw std::invalid_argument("suite " + suite.source_path + ": scene " + entry.name + ": " +
                                e.what());
  }
  if (p.scene.cameras.empty())
    throw std::invalid_argument("suite " + suite.source_path + ": scene " + entry.name +
                                ": no camera");
  sim::CameraSpec& camera = p.scene.cameras.at(0);
  if (entry.width) camera.width = entry.width;
  if (entry.height) camera.height = entry.height;
  if (entry.takes) camera.capture.takes = entry.takes;
  if (entry.max_samples) p.scene.render.max_samples = entry.max_samples;
  if (suite.limits.enabled) {
    camera.limits.light_min_hz = suite.limits.light_min_hz;
    camera.limits.light_max_hz = suite.limits.light_max_hz;
    camera.limits.sensor_max_hz = suite.limits.sensor_max_hz;
  }
  if (!p.scene.is_static())
    throw std::invalid_argument("suite " + suite.source_path + ": scene " + entry.name +
                                " moves: the bench needs static scenes (one truth per frame)");
  sim::validate_scene(p.scene);
  p.rendered = std::make_unique<sim::Simulator>(p.scene, sim::SimulatorOptions{});
  p.rendered->prepare();
  p.own_light.assign(p.scene.lights.size(), 0);
  for (std::size_t l = 0; l < p.scene.lights.size(); ++l)
    p.own_light[l] = p.scene.lights[l].device == 0;
  return p;
}

// The true transient of pixel p over phase at the base frequency f: φ = 2π f L / c (L: optical
// path), only the lights camera 0 drives (what its calibrated moments see).
PhaseDistribution truth_distribution(const sim::TransientImage& t, std::size_t p, double f,
                                     const std::vector<std::uint8_t>& own_light) {
  const double kappa = kTwoPi * f / core::kSpeedOfLight;  // [rad/m]
  PhaseDistribution d;
  for (std::uint32_t k = t.return_begin[p]; k < t.return_begin[p + 1]; ++k) {
    const sim::PathReturn& r = t.returns[k];
    if (r.light >= own_light.size() || !own_light[r.light]) continue;
    if (r.kind == sim::ReturnKind::dirac)
      d.add_atom(kappa * r.path_length_m, r.weight);
    else
      d.add_emg(kappa * r.path_length_m, kappa * r.sigma_m, kappa * r.decay_m, r.weight);
  }
  const std::size_t n = t.pixel_count();
  for (std::size_t c = 0; c < t.bin_lights.size(); ++c) {
    if (t.bin_lights[c] >= own_light.size() || !own_light[t.bin_lights[c]]) continue;
    for (std::uint32_t b = 0; b < t.bin_count; ++b) {
      const float w = t.bins[(c * n + p) * t.bin_count + b];
      if (w > 0) d.add_box(kappa * (t.bin_start_m + b * t.bin_width_m), kappa * t.bin_width_m, w);
    }
  }
  return d;
}

void add_pisarenko(PhaseDistribution& d, const core::PisarenkoResult<double>& fit) {
  d.add_uniform(fit.uniform_lambda);
  for (int k = 0; k < fit.count; ++k) d.add_atom(fit.phase[k], fit.weight[k]);
}

void add_mese(PhaseDistribution& d, std::span<const core::Complex<double>> b) {
  const core::MeseCumulative c = core::mese_cumulative_prepare(b);
  std::vector<double> phases(kCdfGrid + 1), h(kCdfGrid + 1);
  for (int i = 0; i <= kCdfGrid; ++i) {
    phases[i] = kTwoPi * i / kCdfGrid;
    h[i] = i == 0 ? 0.0 : core::mese_cumulative(c, phases[i]);
  }
  d.set_continuous(std::move(phases), std::move(h));
}

enum Choice : std::uint8_t { kFlagged = 0, kSingle = 1, kSparse = 2, kDiffuse = 3 };

// adaptive's model for a pixel, as RangePipeline::solve_adaptive_tile decides it
// (range/src/range_pipeline.cpp): core select_model with the solver's noise, "sparse with more
// than max_sparse returns" handed to MESE; a pixel whose output is not valid counts as flagged.
Choice adaptive_choice(std::span<const core::Complex<float>> b, float noise_sigma_complex,
                       std::uint32_t max_sparse, bool output_valid,
                       core::ModelDecision<float>* decision_out = nullptr) {
  core::ModelSelectionOptions<float> options;
  options.noise_sigma = noise_sigma_complex;
  const core::ModelDecision<float> d = core::select_model<float>(b, options);
  if (decision_out) *decision_out = d;
  if (!output_valid) return kFlagged;
  const bool to_mese =
      (d.model == core::SceneModel::diffuse ||
       (d.model == core::SceneModel::sparse && std::uint32_t(d.returns) > max_sparse)) &&
      d.status == core::PixelStatus::ok;
  if (to_mese) return kDiffuse;
  if (d.model == core::SceneModel::single_return) return kSingle;
  if (d.model == core::SceneModel::sparse) return kSparse;
  return kFlagged;
}

struct Speed {
  double ns_per_pixel = 0, pixels_per_s = 0;
};

// process() repeated until ≥ min_s: `cpu` → the calling thread's CPU time (1 thread: all the
// work runs on the caller, robust to other load), else steady_clock wall time (all cores).
Speed measure_speed(range::RangePipeline& pipeline, const msgs::MomentFrame& frame,
                    msgs::RangeFrame& out, double min_s, bool cpu) {
  pipeline.process(frame, out, nullptr);  // warm-up (caches, pool)
  const auto w0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_s();
  std::uint64_t iterations = 0;
  double elapsed = 0;
  do {
    pipeline.process(frame, out, nullptr);
    ++iterations;
    elapsed = cpu ? thread_cpu_s() - c0
                  : std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  } while (elapsed < min_s);
  const double pixels = double(iterations) * double(frame.width) * frame.height;
  Speed s;
  s.ns_per_pixel = 1e9 * elapsed / pixels;
  s.pixels_per_s = pixels / elapsed;
  return s;
}

std::string snr_text(const std::optional<double>& snr) {
  return snr ? std::to_string(*snr) : std::string("scene");
}

}  // namespace

std::uint64_t stability_cells(const Suite& suite) {
  const StabilityStudy& st = suite.stability;
  if (!st.enabled) return 0;
  return st.m.size() * st.separation_m.size() * (st.snr.size() + st.strength.size());
}

SuiteResult run_suite(const Suite& suite, const RunOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = process_cpu_s();
  SuiteResult result;
  result.threads_all =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());

  std::uint64_t total = stability_cells(suite), done = 0;
  for (const auto& run : suite.runs)
    for (std::uint32_t m : run.m)
      total += run.scenes.size() * suite.base_frequencies(run, m).size() * run.snr.size();
  auto tick = [&] {
    ++done;
    if (options.progress) options.progress(done, total);
  };
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  if (options.progress) options.progress(0, total);

  std::map<std::string, PreparedScene> prepared;
  std::map<std::string, double> snr_at_unit_scale;  // scene|m|f → snr_measured at exposure × 1
  auto out = std::make_unique<msgs::RangeFrame>();

  for (const auto& run : suite.runs) {
    for (const auto& scene_name : run.scenes) {
      const SuiteScene& entry = suite.scene(scene_name);
      if (!prepared.count(scene_name)) {
        log("rendering " + scene_name);
        prepared.emplace(scene_name, prepare_scene(suite, entry));
      }
      const PreparedScene& ps = prepared.at(scene_name);
      for (std::uint32_t m : run.m) {
        for (double f : suite.base_frequencies(run, m)) {
          const std::string key = scene_name + "|" + std::to_string(m) + "|" + std::to_string(f);
          for (const auto& snr_level : run.snr) {
            // Exposure for the SNR level: shot-noise-limited SNR ∝ √exposure, from the SNR
            // measured at the scene's exposure; one correction step if it misses by > 15 %.
            auto capture = [&](double scale) {
              const sim::Scene cfg = detail::configure(ps.scene, m, f, scale);
              return std::make_pair(cfg, detail::calibrate_frames(
                                             cfg, ps.rendered.get(), scale, suite.calibration_takes,
                                             entry.frames + 1, 0.6f, options.source_dir.c_str()));
            };
            const std::size_t n =
                std::size_t(ps.scene.cameras[0].width) * ps.scene.cameras[0].height;
            auto masks = [&](const msgs::GroundTruth& gt, std::vector<std::uint8_t>& scene_pixel,
                             std::vector<std::uint8_t>& multipath) {
              scene_pixel.assign(n, 0);
              multipath.assign(n, 0);
              for (std::size_t p = 0; p < n; ++p) {
                // A true surface (range and direct light); unlike `tofpipe evaluate` no analytic
                // return is required, so external cubes (no analytic returns) count too.
                scene_pixel[p] = gt.range_m[p] > 0 && gt.direct[p] > 0;
                multipath[p] =
                    scene_pixel[p] && gt.indirect[p] > suite.multipath_ratio * gt.direct[p];
              }
            };
            double scale = 1;
            if (snr_level) {
              if (!snr_at_unit_scale.count(key)) {
                auto [cfg, frames] = capture(1.0);
                std::vector<std::uint8_t> sp, mp;
                masks(*frames.truths[0], sp, mp);
                snr_at_unit_scale[key] =
                    detail::measure_noise(*frames.moments[0], *frames.moments[1], sp).snr_median;
              }
              const double s1 = snr_at_unit_scale[key];
              scale = s1 > 0 ? std::pow(*snr_level / s1, 2.0) : 1.0;
            }
            auto [cfg, frames] = capture(scale);
            std::vector<std::uint8_t> scene_pixel, multipath;
            masks(*frames.truths[0], scene_pixel, multipath);
            detail::NoiseEstimate noise =
                detail::measure_noise(*frames.moments[0], *frames.moments[1], scene_pixel);
            if (snr_level && noise.snr_median > 0 &&
                std::abs(noise.snr_median / *snr_level - 1.0) > 0.15) {
              scale *= std::pow(*snr_level / noise.snr_median, 2.0);
              auto retry = capture(scale);
              cfg = std::move(retry.first);
              frames = std::move(retry.second);
              masks(*frames.truths[0], scene_pixel, multipath);
              noise = detail::measure_noise(*frames.moments[0], *frames.moments[1], scene_pixel);
            }
            if (!snr_level) snr_at_unit_scale[key] = noise.snr_median;
            if (!(noise.sigma > 0))
              throw std::runtime_error("bench: " + scene_name + " m = " + std::to_string(m) +
                                       ": no scene pixel (truth return with direct > 0) to " +
                                       "measure the moment noise on");

            const sim::CameraSpec& camera = cfg.cameras.at(0);
            const std::uint32_t width = camera.width, height = camera.height;
            const msgs::MomentFrame& first = *frames.moments[1];
            const double f_frame = first.base_frequency_hz;
            std::uint64_t scene_pixels = 0, mp_pixels = 0;
            for (std::size_t p = 0; p < n; ++p)
              scene_pixels += scene_pixel[p], mp_pixels += multipath[p];
            const double crlb = crlb_range_m(noise.snr_median, f_frame, noise.ratio);
            const bool write_maps =
                !snr_level && f == suite.base_frequencies(run, m).front() &&
                std::any_of(suite.maps.begin(), suite.maps.end(), [&](const SuiteMap& mp) {
                  return mp.scene == scene_name && mp.m == m;
                });
            const std::string map_stem = scene_name + "_m" + std::to_string(m);
            const sim::TransientImage& transient = ps.rendered->transient();

            for (core::Method method : run.methods) {
              if (method == core::Method::two_dirac && m < 4) continue;  // needs b_1..b_4
              range::RangeConfig config;
              config.method = method;
              config.threads = result.threads_all;
              config.intrinsics =
                  range::intrinsics_from_fov(width, height, camera.intrinsics.fov_deg);
              if (camera.intrinsics.fx > 0)
                config.intrinsics = {
                    camera.intrinsics.fx,
                    camera.intrinsics.fy > 0 ? camera.intrinsics.fy : camera.intrinsics.fx,
                    config.intrinsics.cx, config.intrinsics.cy};
              config.solver.noise_sigma = noise.sigma / std::numbers::sqrt2;  // per real part
              range::RangePipeline pipeline;
              pipeline.prepare(config, width, height, m, f_frame);

              ResultRow row;
              row.scene = scene_name;
              row.kind = to_string(entry.kind);
              row.method = std::string(core::to_string(method));
              row.m = m;
              row.base_frequency_hz = f_frame;
              row.snr_level = snr_level;
              row.snr_measured = noise.snr_median;
              row.takes = camera.capture.takes;
              row.width = width;
              row.height = height;
              row.crlb_range_m = crlb;
              row.threads_all = result.threads_all;

              std::vector<float> all_errors, mp_errors;
              std::array<std::uint64_t, 4> choices{};
              double cdf_sum = 0;
              std::uint64_t cdf_count = 0;
              PixelMap error_map, choice_map;
              const std::uint32_t max_sparse = std::max<std::uint32_t>(1, m >= 2 ? m - 2 : 1);
              const float noise_complex = float(config.solver.noise_sigma * std::numbers::sqrt2);
              for (std::size_t i = 1; i < frames.moments.size(); ++i) {
                const msgs::MomentFrame& mf = *frames.moments[i];
                const msgs::GroundTruth& gt = *frames.truths[i];
                pipeline.process(mf, *out, nullptr);
                const bool first_frame = i == 1;
                if (first_frame && write_maps) {
                  error_map.file = map_stem + "_" + row.method + "_error.npy";
                  error_map.width = width;
                  error_map.height = height;
                  error_map.error.assign(n, -1.0f);
                  if (method == core::Method::adaptive) {
                    choice_map.file = map_stem + "_choice.npy";
                    choice_map.width = width;
                    choice_map.height = height;
                    choice_map.choice.assign(n, kFlagged);
                  }
                }
                const std::size_t stride =
                    suite.cdf_pixels == 0
                        ? 0
                        : std::max<std::size_t>(1, scene_pixels / suite.cdf_pixels);
                std::size_t scene_index = 0;
                for (std::size_t p = 0; p < n; ++p) {
                  if (!scene_pixel[p]) continue;
                  row.pixels += 1;
                  row.mp_pixels += multipath[p];
                  const bool valid = valid_output(out->status[p], out->return_count[p]);
                  std::array<core::Complex<float>, core::kMaxSize> bf{};
                  std::array<core::Complex<double>, core::kMaxSize> bd{};
                  for (std::uint32_t j = 0; j <= m; ++j) {
                    bf[j] = {mf.moments_re[j * n + p], j == 0 ? 0.0f : mf.moments_im[j * n + p]};
                    bd[j] = {double(bf[j].real()), double(bf[j].imag())};
                  }
                  const std::span<const core::Complex<float>> pf(bf.data(), m + 1);
                  const std::span<const core::Complex<double>> pd(bd.data(), m + 1);
                  core::ModelDecision<float> decision;
                  Choice choice = kFlagged;
                  if (method == core::Method::adaptive) {
                    choice = adaptive_choice(pf, noise_complex, max_sparse, valid, &decision);
                    ++choices[choice == kFlagged ? 3 : choice - 1];
                    if (first_frame && write_maps) choice_map.choice[p] = choice;
                  }
                  const bool sample_cdf = first_frame && stride > 0 && transient_method(method) &&
                                          valid && (scene_index++ % stride) == 0;
                  if (!valid) continue;
                  const float e = std::abs(out->range_m[p] - gt.range_m[p]);
                  all_errors.push_back(e);
                  if (multipath[p]) mp_errors.push_back(e);
                  if (first_frame && write_maps) error_map.error[p] = e;
                  if (sample_cdf) {
                    PhaseDistribution est;
                    if (method == core::Method::mese ||
                        (method == core::Method::adaptive && choice == kDiffuse)) {
                      add_mese(est, pd);
                    } else if (method == core::Method::adaptive && decision.fit.count > 0) {
                      est.add_uniform(decision.uniform);
                      for (int k = 0; k < decision.fit.count; ++k)
                        est.add_atom(decision.fit.phase[k], decision.fit.weight[k]);
                    } else {
                      add_pisarenko(est, core::pisarenko<double>(pd, {}));
                    }
                    const PhaseDistribution truth_d =
                        truth_distribution(transient, p, f_frame, ps.own_light);
                    const double k = kolmogorov_distance(truth_d, est, kCdfGrid);
                    if (k >= 0) cdf_sum += k, ++cdf_count;
                  }
                }
              }
              row.valid_fraction = row.pixels ? double(all_errors.size()) / double(row.pixels) : 0;
              row.all = error_stats(all_errors);
              row.multipath = error_stats(mp_errors);
              row.quantiles_all = error_quantiles(all_errors);
              row.quantiles_multipath = error_quantiles(mp_errors);
              if (transient_method(method) && cdf_count > 0)
                row.cdf_error = cdf_sum / double(cdf_count);
              if (method == core::Method::adaptive && row.pixels > 0) {
                std::array<double, 4> shares{};
                for (int c = 0; c < 4; ++c) shares[c] = double(choices[c]) / double(row.pixels);
                row.choice = shares;
              }

              // Speed: the same frame, 1 thread (thread CPU time) and all cores (wall time).
              {
                range::RangeConfig one = config;
                one.threads = 1;
                range::RangePipeline single;
                single.prepare(one, width, height, m, f_frame);
                const Speed s1 = measure_speed(single, first, *out, suite.speed_min_seconds, true);
                row.ns_per_pixel_1t = s1.ns_per_pixel;
                row.pixels_per_s_1t = s1.pixels_per_s;
                const Speed sa =
                    measure_speed(pipeline, first, *out, suite.speed_min_seconds, false);
                row.ns_per_pixel_all = sa.ns_per_pixel;
                row.pixels_per_s_all = sa.pixels_per_s;
              }
              if (!error_map.file.empty()) result.maps.push_back(std::move(error_map));
              if (!choice_map.file.empty()) result.maps.push_back(std::move(choice_map));
              char line[256];
              std::snprintf(line, sizeof line,
                            "%s m=%u f=%.4g MHz snr=%s (measured %.1f) %s: %llu px, MAE %.2f cm, "
                            "valid %.1f %%, "
                            "%.0f ns/px",
                            scene_name.c_str(), m, f_frame * 1e-6, snr_text(snr_level).c_str(),
                            noise.snr_median, row.method.c_str(),
                            static_cast<unsigned long long>(row.pixels), row.all.mae_m * 100,
                            row.valid_fraction * 100, row.ns_per_pixel_1t);
              log(line);
              result.rows.push_back(std::move(row));
            }
            tick();
          }
        }
      }
    }
  }
  prepared.clear();

  if (suite.stability.enabled) result.stability = run_stability(suite, options, tick);

  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  result.cpu_s = process_cpu_s() - cpu0;
  return result;
}

}  // namespace tofpipe::bench
