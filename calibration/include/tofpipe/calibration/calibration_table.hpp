// Per-pixel calibration of the moments (seed 000 Sec. 4.2). The calibration setup shows every
// pixel one Dirac at a known optical path length L_cal, so a perfect sensor would measure
//    b_j = b_0·exp(i·2π·f_j·L_cal/c),   f_j = j·f (j ≥ 1), f_0 = low frequency or 0.
// The measured moments r_j deviate by a per-pixel complex factor (phase offset and gain of the
// modulation chain). The table stores, per pixel and j = 0..m,
//    c_j = r_j·exp(−i·2π·f_j·L_cal/c) / |r_ref|,
// r_ref = r_0 when b_0 was measured, r_1 when it was estimated: the calibration moments
// normalised to b_0 = 1 ("to avoid changing overall brightness", Sec. 4.2), so |c_0| = 1 (c_0 = 1
// exactly for unmodulated b_0, e^{iα} for low_frequency: the offset phase there; c_0 = 1 for
// estimated tables). A measurement is calibrated by b_j := b_j,meas / c_j (CalibrationPipeline).
//
// Pixels without calibration signal (saturated in any take, or |r_ref| ≤ min_signal) are recorded
// with c_j = 0 for all j: validate() reports them as dead and rejects the table.
#pragma once

#include <complex>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/calibration/moment_plan.hpp"
#include "tofpipe/calibration/take_averager.hpp"

namespace tofpipe::calibration {

/// One pixel that makes a table unusable, for the report.
struct TablePixelProblem {
  std::uint32_t x = 0, y = 0;
  std::uint32_t j = 0;  ///< moment index
  std::string what;     ///< e.g. "c2.re is NaN", "|c1| = 0.003 < 0.1 × median 0.92"
};

/// validate()'s findings. ok is false if any pixel is dead or any value non-finite.
struct TableReport {
  bool ok = true;
  std::size_t pixels = 0;
  std::size_t non_finite_values = 0;        ///< NaN / inf entries over all channels
  std::size_t dead_pixels = 0;              ///< pixels with a gain outside the limits or c_0 wrong
  std::vector<TablePixelProblem> examples;  ///< the first few problems
  std::vector<std::string> field_problems;  ///< header fields out of range (name and value)
  std::string summary() const;              ///< one paragraph for logs and the CLI
};

struct TableLimits {
  /// |c_j| below this × the median |c_j| over all pixels: dead (no modulation there) [1].
  float min_relative_gain = 0.1f;
  /// |c_j| above this × the median: dead (a broken or dark reference) [1].
  float max_relative_gain = 10.0f;
  /// |c_j| below this is dead whatever the median (a table that is zero everywhere) [1].
  float min_gain = 1e-3f;
  /// | |c_ref| − 1 | above this: not normalised (dead pixel recorded as 0, or a corrupt file) [1].
  float normalisation_tolerance = 1e-3f;
  std::size_t max_examples = 10;
};

struct RecordParams {
  double calibration_path_m = 0;  ///< L_cal: optical path of the calibration Dirac [m]
  TakeAveragingParams averaging{};
  float min_signal = 1.0f;  ///< |r_ref| at or below this is no signal (dead) [DN]
};

/// What record() saw (for `tofpipe calibrate`'s report).
struct RecordSummary {
  TakeRejection rejection;
  std::size_t saturated_pixels = 0;  ///< saturated in a kept take
  std::size_t dark_pixels = 0;       ///< |r_ref| ≤ min_signal
};

class CalibrationTable {
 public:
  std::uint32_t width = 0, height = 0;
  std::uint32_t m = 0;
  double base_frequency_hz = 0;  ///< [Hz]
  ZerothMoment zeroth = ZerothMoment::estimated;
  double zeroth_frequency_hz = 0;  ///< low_frequency mode [Hz]
  std::uint32_t phase_scheme = 0;  ///< of the harmonic quads it was recorded with
  std::uint32_t phase_steps = 1;
  double calibration_path_m = 0;  ///< L_cal [m]
  std::uint32_t takes = 0;        ///< takes averaged (after rejection)
  std::string source;             ///< file it was read from ("" if recorded)
  /// c_j planar: c_re[j·pixels + y·width + x], j = 0..m.
  std::vector<float> c_re, c_im;

  std::size_t pixel_count() const noexcept { return std::size_t(width) * height; }
  std::complex<float> factor(std::uint32_t j, std::size_t pixel) const noexcept {
    return {c_re[j * pixel_count() + pixel], c_im[j * pixel_count() + pixel]};
  }
  /// Sizes and zeroes the planes for a plan's size, m and modes.
  void allocate_for(const MomentPlan& plan);

  /// Records the table from N demodulated takes of the calibration setup: outlier-take rejection
  /// and averaging (take_averager.hpp), the L_cal phase divided out, normalised to b_0 = 1.
  /// Throws std::invalid_argument if the takes do not match the plan or every take is rejected.
  static CalibrationTable record(const MomentPlan& plan, std::span<const DemodulatedFrame> takes,
                                 const RecordParams& params, RecordSummary* summary = nullptr);

  /// Non-finite values, dead pixels (gains outside limits, c_ref not normalised), consistency of
  /// the header fields. Allocation happens (the report), not for the hot path.
  TableReport validate(const TableLimits& limits = {}) const;

  /// Throws std::invalid_argument (message names the table, the field and both values) if the
  /// table cannot calibrate frames of this plan: size, m < plan m, base / zeroth frequency, b_0
  /// mode (a measured b_0 needs a table recorded with the same mode), phase scheme.
  void check_compatible(const MomentPlan& plan, bool b0_estimated) const;
};

}  // namespace tofpipe::calibration
