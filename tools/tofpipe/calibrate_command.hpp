// `tofpipe calibrate`: records the per-pixel calibration table (seed 000 Sec. 4.2) of the camera of
// a target scene, in the calibration setup (seed 000 Fig. 4: the light pointed at the sensor
// through a diffuser, one Dirac per pixel at a known path), and writes it as an EXR file
// (docs/calibration.md "Table format").
//
//   tofpipe calibrate --scene sim/scenes/mirror_wall.yaml --out
//   build-run/calibration/mirror_wall.exr
//       [--camera NAME|INDEX] [--takes 20] [--seed S]
//       [--calibration-scene sim/scenes/calibration.yaml]
//       [--base-frequency-hz F] [--order M] [--exposure-s T] [--zeroth-moment MODE]
//       [--phase-scheme SCHEME] [--phase-steps N]      (the sim node's plan parameters)
//
// The camera that is calibrated is THE SAME CAMERA the target scene (and so the sim node) uses:
// its sensor spec (incl. the fixed pattern, which the sim draws from the scene seed and the camera
// index), capture (order, frequencies, b_0 mode, phase scheme), resolution, limits and seed are
// put into the calibration scene's synthetic-Dirac setup in place of the setup's own camera. N
// takes go through sim::Simulator (progress bar on stderr), are demodulated, outlier takes are
// rejected and the rest averaged (CalibrationTable::record), the table is validated (dead pixels,
// NaN: the report, exit 1, nothing written) and checked against the target camera's default plan,
// then written. A summary goes to stdout: takes used / rejected, per moment the phase offset (mean
// and RMS spread over the pixels) and the gain range.
// Exit codes: 0 ok, 1 table rejected or I/O failure, 2 bad scene or arguments.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "tofpipe/calibration/sim_setup.hpp"
#include "tofpipe/sim/scene.hpp"

namespace CLI {
class App;
}

namespace tofpipe::cli {

struct CalibrateOptions {
  std::string scene;  ///< the target scene whose camera is calibrated
  std::string out;    ///< the table file to write (.exr; folders are created)
  std::string calibration_scene = "sim/scenes/calibration.yaml";  ///< the Dirac setup
  std::string camera = "0";  ///< camera of the target scene: index or name
  std::uint32_t takes = 20;  ///< takes recorded (outliers rejected), 1..kMaxTakes
  std::int64_t seed = -1;    ///< -1: the target scene's render.seed (what the sim node uses)
  bool progress = true;      ///< progress bar on stderr
  // The capture plan as the sim node's launch parameters give it (replacing the camera's
  // `capture:` block; 0 / -1 / "" keep the scene's value): the table must be recorded with the
  // plan the sim runs (CalibrationTable::check_compatible).
  double base_frequency_hz = 0;  ///< f [Hz]
  std::int32_t order = -1;       ///< m
  double exposure_s = 0;         ///< per quad [s]
  std::string zeroth_moment;     ///< low_frequency | unmodulated | estimated
  std::string phase_scheme;      ///< single | harmonic_cancellation | arccos
  std::uint32_t phase_steps = 0;
};

/// Applies the plan options above to a camera's capture (as the sim node does).
void apply_plan_options(const CalibrateOptions& options, sim::CaptureSpec& capture);

// The setup and its takes: tofpipe::calibration_sim_setup (calibration/sim_setup), shared with
// `tofpipe evaluate` and `tofpipe bench`.
using calibration::kFirstCalibrationFrame;
using calibration::make_calibration_setup;

/// Registers `calibrate` on the `tofpipe` app.
void add_calibrate_command(CLI::App& root);

/// The body of `calibrate`; returns the exit code, errors and the report to `err`, the summary to
/// `out`.
int run_calibrate(const CalibrateOptions& options, std::ostream& out, std::ostream& err);

}  // namespace tofpipe::cli
