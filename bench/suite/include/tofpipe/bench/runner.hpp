// `tofpipe bench`'s runner (issue 6 §1): every configuration of a suite (scene × method × m ×
// base frequency × SNR level) through the code the nodes use — sim::Simulator →
// calibration::CalibrationPipeline → range::RangePipeline — and the two-return stability maps.
// What it measures is defined in docs/bench.md; bench/suite/include/tofpipe/bench/writers.hpp
// writes it in the files /tmp/h/bench-conventions.md (and docs/bench.md) fix.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tofpipe/bench/metrics.hpp"
#include "tofpipe/bench/suite.hpp"

namespace tofpipe::bench {

/// One row of results.csv.
struct ResultRow {
  std::string scene, kind, method;
  std::uint32_t m = 0;
  double base_frequency_hz = 0;
  std::optional<double> snr_level;  ///< nullopt: the scene's own exposure ("scene")
  double snr_measured = 0;
  std::uint32_t takes = 0, width = 0, height = 0;
  std::uint64_t pixels = 0;   ///< scene pixels (with a true return) × evaluated frames
  double valid_fraction = 0;  ///< share of them the method reports valid
  ErrorStats all;
  std::uint64_t mp_pixels = 0;  ///< multipath pixels × evaluated frames
  ErrorStats multipath;
  std::optional<double> cdf_error;  ///< transient methods only
  double crlb_range_m = 0;
  double ns_per_pixel_1t = 0, pixels_per_s_1t = 0, ns_per_pixel_all = 0, pixels_per_s_all = 0;
  std::uint32_t threads_all = 0;
  /// adaptive only: shares of scene pixels called single / sparse / diffuse / flagged.
  std::optional<std::array<double, 4>> choice;
  std::vector<double> quantiles_all, quantiles_multipath;  ///< errors.csv (101 values or empty)
};

/// One row of stability.csv.
struct StabilityRow {
  std::string map;  ///< separation_snr | strength_separation
  std::string method;
  std::uint32_t m = 0;
  double base_frequency_hz = 0, separation_m = 0, snr = 0, relative_strength = 0;
  std::uint32_t trials = 0;
  double success_rate = 0;
  std::optional<double> success_rate_both;  ///< pisarenko, two_dirac (two returns reported)
  double snr_measured = 0;                  ///< what the cell achieved (docs, not in the CSV)
};

/// A per-pixel map for maps/*.npy (row-major H×W).
struct PixelMap {
  std::string file;  ///< e.g. corner_range_m4_choice.npy
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> choice;  ///< uint8 map (adaptive choice) or empty
  std::vector<float> error;          ///< float32 map (|error| [m], −1 invalid) or empty
};

struct SuiteResult {
  std::vector<ResultRow> rows;
  std::vector<StabilityRow> stability;
  std::vector<PixelMap> maps;
  std::uint32_t threads_all = 0;
  double wall_s = 0, cpu_s = 0;  ///< whole run (process CPU time)
};

struct RunOptions {
  std::uint32_t threads = 0;     ///< "all cores" thread count; 0: hardware_concurrency
  std::string source_dir = ".";  ///< repository root (sim/scenes/calibration.yaml)
  /// Progress: work units done of total (a configuration or a stability cell each).
  std::function<void(std::uint64_t, std::uint64_t)> progress;
  std::function<void(const std::string&)> log;  ///< one line per configuration (may be empty)
};

/// Runs the suite. Throws std::runtime_error / std::invalid_argument (a scene that does not
/// load or validate with the suite's overrides names the scene and the field).
SuiteResult run_suite(const Suite& suite, const RunOptions& options);

/// The stability maps alone (run_suite calls it when suite.stability.enabled).
std::vector<StabilityRow> run_stability(const Suite& suite, const RunOptions& options,
                                        const std::function<void()>& cell_done);
/// Stability cells of the suite (progress accounting).
std::uint64_t stability_cells(const Suite& suite);

}  // namespace tofpipe::bench
