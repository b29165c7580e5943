// `tofpipe calibrate` (calibrate_command.hpp).
#include "calibrate_command.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <complex>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "tofpipe/calibration/calibration_table.hpp"
#include "tofpipe/calibration/calibration_table_io.hpp"
#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/calibration/moment_plan.hpp"
#include "tofpipe/calibration/take_averager.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/progress_bar.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/scene_lookup.hpp"
#include "tofpipe/sim/simulator.hpp"

#ifndef TOFPIPE_SOURCE_DIR
#define TOFPIPE_SOURCE_DIR "."
#endif

namespace tofpipe::cli {
namespace {

namespace fs = std::filesystem;
using runtime::kExitOk;
using runtime::kExitRuntimeFailure;
using runtime::kExitUsageError;

std::string resolve(const std::string& path) {
  return sim::resolve_source_path(path, TOFPIPE_SOURCE_DIR);
}

/// `camera` is an index ("0") or a camera name ("tof0"); throws std::invalid_argument.
std::uint32_t camera_index(const sim::Scene& scene, const std::string& camera) {
  if (const auto index = sim::find_camera(scene, camera)) return *index;
  throw std::invalid_argument(fmt::format("--camera: no camera '{}' in scene '{}' (cameras: {})",
                                          camera, scene.name, sim::camera_list(scene)));
}

/// Phase offset and gain of one moment's table plane over all pixels.
struct PlaneSummary {
  double mean_phase_rad = 0;  ///< circular mean of arg c_j [rad]
  double phase_rms_rad = 0;   ///< RMS of arg c_j about that mean [rad]
  double phase_rms_abs = 0;   ///< RMS of arg c_j itself (offset included) [rad]
  double min_gain = 0;        ///< min |c_j| [1]
  double max_gain = 0;        ///< max |c_j| [1]
};

PlaneSummary summarise_plane(const calibration::CalibrationTable& table, std::uint32_t j) {
  const std::size_t n = table.pixel_count();
  std::complex<double> direction = 0;
  PlaneSummary s;
  s.min_gain = INFINITY;
  for (std::size_t p = 0; p < n; ++p) {
    const std::complex<double> c(table.factor(j, p));
    const double gain = std::abs(c);
    s.min_gain = std::min(s.min_gain, gain);
    s.max_gain = std::max(s.max_gain, gain);
    if (gain > 0) direction += c / gain;
  }
  s.mean_phase_rad = std::arg(direction);
  double sum2 = 0, sum2_abs = 0;
  for (std::size_t p = 0; p < n; ++p) {
    const std::complex<double> c(table.factor(j, p));
    const double deviation = std::arg(c * std::polar(1.0, -s.mean_phase_rad));
    sum2 += deviation * deviation;
    sum2_abs += std::arg(c) * std::arg(c);
  }
  s.phase_rms_rad = std::sqrt(sum2 / double(n));
  s.phase_rms_abs = std::sqrt(sum2_abs / double(n));
  return s;
}

}  // namespace

void apply_plan_options(const CalibrateOptions& options, sim::CaptureSpec& capture) {
  if (options.base_frequency_hz > 0) capture.base_frequency_hz = options.base_frequency_hz;
  if (options.order >= 0) capture.order = static_cast<std::uint32_t>(options.order);
  if (options.exposure_s > 0) capture.exposure_s = options.exposure_s;
  if (options.zeroth_moment == "low_frequency")
    capture.zeroth_moment = sim::ZerothMoment::low_frequency;
  if (options.zeroth_moment == "unmodulated")
    capture.zeroth_moment = sim::ZerothMoment::unmodulated;
  if (options.zeroth_moment == "estimated") capture.zeroth_moment = sim::ZerothMoment::estimated;
  if (options.phase_scheme == "single") capture.phase_scheme = sim::PhaseScheme::single;
  if (options.phase_scheme == "harmonic_cancellation")
    capture.phase_scheme = sim::PhaseScheme::harmonic_cancellation;
  if (options.phase_scheme == "arccos") capture.phase_scheme = sim::PhaseScheme::arccos;
  if (options.phase_steps > 0) capture.phase_steps = options.phase_steps;
}

int run_calibrate(const CalibrateOptions& options, std::ostream& out, std::ostream& err) {
  const auto usage = [&](const std::string& text) {
    err << "tofpipe calibrate: error: " << text << "\n";
    return kExitUsageError;
  };
  const auto failure = [&](const std::string& text) {
    err << "tofpipe calibrate: error: " << text << "\n";
    return kExitRuntimeFailure;
  };
  if (options.takes < 1 || options.takes > calibration::kMaxTakes) {
    return usage(fmt::format("--takes {} outside 1..{}", options.takes, calibration::kMaxTakes));
  }
  if (options.out.empty()) return usage("--out: the table file is required");

  // ---- the target camera and the setup it is put into ----
  sim::Scene target, setup_file, setup;
  std::uint32_t camera = 0;
  try {
    target = sim::load_scene(resolve(options.scene));
    if (options.seed >= 0) target.render.seed = static_cast<std::uint64_t>(options.seed);
    camera = camera_index(target, options.camera);
    apply_plan_options(options, target.cameras[camera].capture);
    sim::validate_scene(target);  // the plan options within the camera's limits
    setup_file = sim::load_scene(resolve(options.calibration_scene));
    setup = make_calibration_setup(target, camera, setup_file);
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  const sim::CameraSpec& cam = setup.cameras[0];
  // ---- N takes through the simulator ----
  calibration::SetupTakes rendered;
  try {
    std::unique_ptr<sim::ProgressBar> bar;
    if (options.progress) {
      bar = std::make_unique<sim::ProgressBar>(
          fmt::format("calibrate {} ({} takes)", cam.name, options.takes), stderr);
    }
    rendered = calibration::render_setup_takes(setup, options.takes, kFirstCalibrationFrame,
                                               [&](std::uint32_t done, std::uint32_t total) {
                                                 if (bar) (*bar)(done, total);
                                               });
    if (bar) bar->finish();
  } catch (const std::invalid_argument& e) {
    return usage(fmt::format("scene '{}' camera '{}': {}", target.name, cam.name, e.what()));
  } catch (const std::runtime_error& e) {
    return failure(e.what());
  }
  const calibration::MomentPlan& plan = rendered.plan;
  std::vector<calibration::DemodulatedFrame>& takes = rendered.takes;

  // ---- record, validate, check against the target's own plan ----
  calibration::RecordSummary recorded;
  calibration::CalibrationTable table;
  try {
    table = calibration::CalibrationTable::record(
        plan, takes, {.calibration_path_m = setup.synthetic_returns[0].path_length_m}, &recorded);
  } catch (const std::invalid_argument& e) {
    return failure(e.what());
  }
  const calibration::TableReport report = table.validate();
  if (!report.ok) {
    err << "tofpipe calibrate: the recorded table is REJECTED, nothing written to '" << options.out
        << "':\n  " << report.summary() << "\n";
    if (recorded.saturated_pixels > 0 || recorded.dark_pixels > 0) {
      err << fmt::format(
          "  {} pixels saturated in a kept take, {} without calibration signal: adjust the setup's "
          "light (power, synthetic_returns weight) for this sensor\n",
          recorded.saturated_pixels, recorded.dark_pixels);
    }
    return kExitRuntimeFailure;
  }
  try {
    const auto quads = sim::default_quads(target.cameras[camera]);
    const calibration::MomentPlan target_plan = calibration::analyse_plan(
        quads, target.cameras[camera].width, target.cameras[camera].height);
    table.check_compatible(target_plan, target_plan.zeroth == calibration::ZerothMoment::estimated);
  } catch (const std::exception& e) {
    return failure(std::string("the table does not fit the target camera's plan: ") + e.what());
  }

  // ---- write, and read back the way the calibration node will ----
  try {
    const fs::path path(options.out);
    if (path.has_parent_path()) fs::create_directories(path.parent_path());
    calibration::write_calibration_table(table, options.out);
    (void)calibration::load_calibration_table(options.out, cam.width, cam.height);
  } catch (const std::exception& e) {
    return failure(e.what());
  }

  // ---- summary ----
  const auto& rejection = recorded.rejection;
  std::string rejected;
  for (std::uint32_t t = 0; t < rejection.takes; ++t) {
    if (rejection.rejected[t]) {
      rejected +=
          fmt::format("{}take {} ({:.0f} % of pixels voted outlier)", rejected.empty() ? "" : ", ",
                      t, 100.0 * rejection.outlier_vote_fraction[t]);
    }
  }
  out << fmt::format("calibration table {}\n", options.out);
  out << fmt::format(
      "  camera '{}' of scene '{}' ({}), {}x{}, seed {}, in setup '{}' (Dirac at {:.3f} m path)\n",
      cam.name, target.name, target.source_path, cam.width, cam.height, setup.render.seed,
      setup_file.name, table.calibration_path_m);
  out << fmt::format("  plan: m = {} at {:.6g} MHz, b0 {}{}, phase scheme {} (n = {})\n", plan.m,
                     plan.base_frequency_hz * 1e-6, calibration::to_string(plan.zeroth),
                     plan.zeroth == calibration::ZerothMoment::low_frequency
                         ? fmt::format(" at {:.6g} MHz", plan.zeroth_frequency_hz * 1e-6)
                         : std::string(),
                     plan.phase_scheme, plan.phase_steps);
  out << fmt::format("  takes: {} used, {} rejected{}{}\n", table.takes, rejection.rejected_count,
                     rejected.empty() ? "" : ": ", rejected);
  out << fmt::format("  pixels: {} saturated, {} dark; {}\n", recorded.saturated_pixels,
                     recorded.dark_pixels, report.summary());
  out << "  moment  freq [MHz]  phase offset mean [rad]  RMS spread [rad]  gain min..max\n";
  const std::uint32_t first = plan.zeroth == calibration::ZerothMoment::low_frequency ? 0 : 1;
  for (std::uint32_t j = first; j <= table.m; ++j) {
    const PlaneSummary s = summarise_plane(table, j);
    out << fmt::format("  c{}      {:10.4f}  {:23.4f}  {:16.4f}  {:.4f}..{:.4f}\n", j,
                       plan.frequency_of(j) * 1e-6, s.mean_phase_rad, s.phase_rms_rad, s.min_gain,
                       s.max_gain);
  }
  return kExitOk;
}

void add_calibrate_command(CLI::App& root) {
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* command = root.add_subcommand(
      "calibrate",
      "Record the per-pixel calibration table of a scene's camera in the calibration setup "
      "(seed 000 Sec. 4.2: light through a diffuser onto the sensor), validate it, write it as "
      "EXR");
  command->add_option("--scene", options->scene, "target scene whose camera is calibrated")
      ->required();
  command->add_option("--out", options->out, "table file to write (.exr)")->required();
  command->add_option("--camera", options->camera, "camera of the scene: index or name")
      ->capture_default_str();
  command
      ->add_option("--takes", options->takes,
                   "takes recorded; outlier takes are rejected before averaging")
      ->check(CLI::Range(std::uint32_t{1}, calibration::kMaxTakes))
      ->capture_default_str();
  command
      ->add_option("--seed", options->seed,
                   "scene seed (-1: the scene's render.seed); use the sim node's seed, the fixed "
                   "pattern depends on it")
      ->capture_default_str();
  command
      ->add_option("--calibration-scene", options->calibration_scene,
                   "the calibration setup (one synthetic Dirac per pixel)")
      ->capture_default_str();
  command->add_flag("!--no-progress", options->progress, "no progress bar");
  // The sim node's plan parameters (launch/sim.yaml passes the same): 0 / -1 / "" = the scene's.
  command->add_option("--base-frequency-hz", options->base_frequency_hz, "plan: base frequency f")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  command->add_option("--order", options->order, "plan: harmonics m (-1: the scene's)")
      ->check(CLI::Range(-1, 8))
      ->capture_default_str();
  command->add_option("--exposure-s", options->exposure_s, "plan: exposure per quad [s]")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command->add_option("--zeroth-moment", options->zeroth_moment, "plan: how b0 is captured")
      ->check(CLI::IsMember({"", "low_frequency", "unmodulated", "estimated"}));
  command->add_option("--phase-scheme", options->phase_scheme, "plan: in-exposure phase scheme")
      ->check(CLI::IsMember({"", "single", "harmonic_cancellation", "arccos"}));
  command->add_option("--phase-steps", options->phase_steps, "plan: phase scheme sub-exposures")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  command->callback([options] { exit_with(run_calibrate(*options, std::cout, std::cerr)); });
}

}  // namespace tofpipe::cli
