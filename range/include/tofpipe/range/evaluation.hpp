// Accuracy evaluation of the range methods against the simulator's ground truth (issue 5,
// acceptance "Accuracy"), in process, without transport: sim → calibration → range.
//   1. Calibration table: sim/scenes/calibration.yaml's synthetic Dirac (seed 000 Sec. 4.2) seen
//      by the SAME camera as the scene (its sensor, fixed pattern, size, capture: the scene's
//      camera copied in, the scene's render seed, so the fixed pattern is the same), recorded
//      from `calibration_takes` takes (CalibrationTable::record).
//   2. The scene with its capture overridden (m, base frequency) runs `frames` output frames of
//      `takes` takes each through calibration::CalibrationPipeline.
//   3. Every method's RangePipeline on the same MomentFrames; errors |range − truth| against
//      GroundTruth.range_m of the frame's first take (static scenes: identical truth per take).
// Pixels: "scene pixels" have a true return (GroundTruth.return_count > 0). A method's errors are
// taken over the scene pixels it reports valid (status ok / biased / merged_returns with a
// return); "flagged" is the share of scene pixels it does not. "Multipath pixels": truth
// indirect / direct > multipath_ratio (default 5 %).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tofpipe/core/batch.hpp"

namespace tofpipe::range {

struct EvaluationOptions {
  std::string scene_path;
  std::vector<core::Method> methods;    ///< empty: all six
  std::uint32_t m = 0;                  ///< 0: the scene's capture order
  double base_frequency_hz = 0;         ///< 0: the scene's
  std::uint32_t frames = 1;             ///< output (averaged) frames evaluated
  std::uint32_t takes = 0;              ///< takes per output frame; 0: the scene's capture takes
  std::uint32_t width = 0, height = 0;  ///< 0: the scene camera's (smaller: quick tests)
  std::uint32_t calibration_takes = 20;
  bool shot_noise = true;
  float smoothing_sigma_px = 0.6f;  ///< calibration's Gaussian σ [px]
  double multipath_ratio = 0.05;    ///< truth indirect / direct above this: multipath pixel
  std::uint32_t threads = 0;        ///< range threads (0: all cores)
  /// Noise σ per complex moment for adaptive / two_frequency [moment units]; 0: measured from
  /// the calibrated frames (the spread of b_1 over the takes, see docs/range.md).
  double noise_sigma = 0;
  /// A return counts if its weight ≥ this × the strongest (BatchParams::relative_threshold).
  float relative_threshold = 0.1f;
  /// adaptive: sparse fits of more returns go to the MESE
  /// (RangeConfig::adaptive_max_sparse_returns; 0: max(1, m − 2), as the range node's default).
  std::uint32_t adaptive_max_sparse_returns = 0;
  std::function<void(std::string_view)> progress;  ///< one line per stage (may be empty)
};

struct ErrorStatistics {
  std::uint64_t pixels = 0;  ///< pixels with a valid estimate
  double mae_m = 0, median_m = 0, rmse_m = 0;
  double within_1cm = 0, within_2cm = 0, within_5cm = 0;  ///< shares [0, 1]
  double outlier_rate = 0;                                ///< share with error > 10 cm
  double flagged = 0;  ///< share of the set's pixels not reported valid
};

/// Statistics of absolute range errors [m] (`flagged` stays 0: the caller knows the set). The
/// median is the mean of the two middle order statistics for even n; empty input: all zero.
/// Shared by `tofpipe evaluate` and `tofpipe bench` (bench/suite/src/metrics.cpp).
ErrorStatistics error_statistics(std::span<const float> errors);

struct MethodEvaluation {
  core::Method method = core::Method::adaptive;
  ErrorStatistics all;        ///< every scene pixel
  ErrorStatistics multipath;  ///< multipath pixels only
  double process_ms = 0;      ///< mean RangePipeline::process time per frame (this machine)
  /// mean CPU time of the calling thread in process() per frame [ms] (all of it with threads = 1)
  double process_cpu_ms = 0;
  /// The direct/indirect separation (RangeFrame direct) against the truth, over the scene pixels
  /// with a valid estimate: the share of the light in the direct return, estimated direct / b₀ (b₀
  /// of the calibrated MomentFrame) against the truth's direct / (direct + indirect).
  double direct_share_mae = 0;    ///< mean |estimated − true share|
  double direct_share_mean = 0;   ///< mean estimated share
  double direct_share_truth = 0;  ///< mean true share on the same pixels
};

struct EvaluationResult {
  std::string scene;
  std::uint32_t width = 0, height = 0, m = 0, frames = 0, takes = 0;
  double base_frequency_hz = 0;
  double noise_sigma = 0;  ///< what adaptive / two_frequency used
  /// the K_max adaptive used (the solver's, ≥ 1); 0 when adaptive was not evaluated
  std::uint32_t adaptive_max_sparse_returns = 0;
  std::uint64_t scene_pixels = 0;       ///< per frame
  std::uint64_t multipath_pixels = 0;   ///< per frame
  double calibration_residual_rad = 0;  ///< RMS phase of b_1 after calibration, first frame's
                                        ///< single-return pixels (0 if none)
  std::vector<MethodEvaluation> methods;
};

/// Runs the evaluation. Throws (std::invalid_argument / std::runtime_error) on a bad scene,
/// bad options or a calibration table that does not validate.
EvaluationResult evaluate(const EvaluationOptions& options);

/// The result as an aligned text table (one row per method and pixel set).
std::string format_table(const EvaluationResult& result);
/// The result as JSON (one object; methods as an array).
std::string format_json(const EvaluationResult& result);

}  // namespace tofpipe::range
