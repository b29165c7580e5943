// The calibration node's per-frame work: RawFrames in, calibrated MomentFrames out (issue 5):
//   1. demodulate every take (moment_demodulator.hpp: least squares per frequency, b_0 mode);
//   2. when N takes are in: reject outlier takes, average the rest (take_averager.hpp);
//   3. divide by the calibration table, b_j := b_j / c_j (calibration_table.hpp, seed 000 Sec.
//      4.2); a measured b_0 := |b_0 / c_0| (|c_0| = 1: the magnitude, which the low-frequency
//      phase of the scene's paths does not shrink to first order);
//      the no-signal test (measured b_0): |b_0| < k·σ(b_0) is no_signal, σ(b_0) from the pixel's
//      own buckets through the sensor noise model (moment_demodulator.hpp SensorNoise), over N
//      averaged takes σ/√N (docs/calibration.md "No signal");
//   4. optional masked Gaussian smoothing (σ default 0.6 px) over valid pixels;
//   5. b_0 estimated (Sec. 4.3, core::estimate_b0) when the plan or config says so;
//   6. validity check and biasing (Prop. 1, Sec. 4.3: fast_bias.hpp, λ_min ≥ (1+1e-4)·ε·b_0);
//   7. per-pixel status; never a NaN: a non-finite result is written as 0 with
//      invalid_measurement.
// Status precedence per pixel: outlier (every take rejected) > saturated (a bucket of a kept take
// reached saturation_level) > invalid_measurement (non-finite, or indefinite with biasing off) >
// no_signal (b_0 < k·σ(b_0), or b_0 ≤ min_b0_signal) > biased (biasing changed b) > ok. Pixels that
// are not ok keep finite calibrated moments (outlier: zeros) and are excluded from smoothing and
// biasing.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "tofpipe/calibration/band_pool.hpp"
#include "tofpipe/calibration/calibration_table.hpp"
#include "tofpipe/calibration/fast_bias.hpp"
#include "tofpipe/calibration/gaussian_smoothing.hpp"
#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/calibration/take_averager.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/raw_frame.hpp"

namespace tofpipe::calibration {

enum class B0Mode : std::uint8_t {
  measured,   ///< from the plan's frequency_index-0 quads (low frequency or unmodulated)
  estimated,  ///< core::estimate_b0 (Sec. 4.3); the plan's b_0 quads, if any, are ignored
};

struct CalibrationConfig {
  std::uint32_t m = 0;  ///< harmonics output, 1..plan m; 0 = the plan's m
  B0Mode b0 = B0Mode::measured;
  std::uint32_t takes = 1;  ///< N takes averaged per output frame, 1..kMaxTakes
  TakeAveragingParams averaging{};
  float smoothing_sigma_px = 0.6f;  ///< Gaussian σ [px]; 0 = off
  bool apply_bias = true;           ///< bias indefinite pixels (else: invalid_measurement)
  float relative_bias = float(core::kDefaultRelativeBias);  ///< ε / b_0 (Sec. 6: 4e-3)
  core::BiasMode bias_mode = core::BiasMode::raise_b0;
  float min_b0_signal = 1.0f;  ///< b_0 at or below this is no_signal [DN] (absolute floor)
  /// k of the no-signal test: measured |b_0| < k·σ(b_0) is no_signal [1]; 0 = off. 5: pure noise
  /// passes with probability e^{−k²/2} = 4e-6, a pixel at b_0 SNR 10 is flagged with 3e-7.
  float no_signal_sigmas = 5.0f;
  // The sensor's noise model for σ(b_0) (defaults: sim::SensorSpec's).
  float conversion_gain_e_per_dn = 5.0f;  ///< [e/DN], > 0
  float read_noise_electrons = 6.0f;      ///< RMS [e], ≥ 0
  float black_level_dn = 64.0f;           ///< ADC offset of the raw buckets [DN], ≥ 0
  /// Threads for the per-pixel work (row bands of every step; only the take rejection's decision
  /// from the summed votes is serial; 1 = the caller's only). Same output, bit for bit, for any
  /// value.
  std::uint32_t threads = 1;
};

inline constexpr std::uint32_t kMaxThreads = 16;

enum class PushResult : std::uint8_t {
  collecting,     ///< take stored, waiting for more
  frame_ready,    ///< `out` holds a new calibrated MomentFrame
  size_mismatch,  ///< frame size differs from the prepared one (take dropped)
  plan_mismatch,  ///< the frame's quads differ from the prepared plan (take dropped; re-prepare)
};

/// What the last output frame contained.
struct FrameStatistics {
  std::array<std::uint32_t, 11> status_counts{};  ///< per core::PixelStatus value
  TakeRejection rejection;
  std::uint32_t count(core::PixelStatus s) const noexcept { return status_counts[std::size_t(s)]; }
};

class CalibrationPipeline {
 public:
  /// Validates everything (config fields, the plan, the table: validate() and compatibility) and
  /// allocates the take buffers. Throws std::invalid_argument naming field and value.
  void prepare(const CalibrationConfig& config, CalibrationTable table,
               std::span<const msgs::QuadSettings> quads, std::uint32_t width,
               std::uint32_t height);

  /// One raw frame (one take). When the N-th take arrives, writes `out`. noexcept and
  /// allocation-free; `out` is only touched on frame_ready.
  PushResult push(const msgs::RawFrame& raw, msgs::MomentFrame& out) noexcept;

  /// Drops the takes collected so far (e.g. after a plan change upstream).
  void reset() noexcept { collected_ = 0; }

  const MomentPlan& plan() const noexcept { return demodulator_.plan(); }
  const CalibrationTable& table() const noexcept { return table_; }
  const CalibrationConfig& config() const noexcept { return config_; }
  std::uint32_t output_order() const noexcept { return m_; }
  const FrameStatistics& last_statistics() const noexcept { return statistics_; }

 private:
  void calibrate(msgs::MomentFrame& out) noexcept;
  // task(this, b, bands) for every row band: on the BandPool, or here when there is one band.
  void run_bands(BandPool::Task task) noexcept;
  // The per-band parts of a frame (rows [first, last) of the band; each writes only its own
  // pixels, and reads other rows only of data finished before its run, so any number of bands
  // gives the same bits):
  // demodulation of take collected_ (takes > 1: one run per take, in push), with the last take
  // the outlier votes of step 2;
  void demodulate_band(std::uint32_t band, std::uint32_t bands) noexcept;
  // steps 1 (takes == 1: the demodulation) or 2's mean of the kept takes, the σ²(b_0) of the
  // mean, 3 (table, no-signal test, status) and the row pass of step 4 (smoothing);
  void calibrate_band(std::uint32_t band, std::uint32_t bands) noexcept;
  // the column pass of step 4, steps 5–6 (bias_band) and 7 (the last check, statuses, counts).
  void finish_band(std::uint32_t band, std::uint32_t bands) noexcept;
  // Steps 5–6 (b_0 estimate, no-signal test, biasing) for the pixels of one row band.
  void bias_band(std::uint32_t band, std::uint32_t bands) noexcept;

  CalibrationConfig config_;
  CalibrationTable table_;
  MomentDemodulator demodulator_;
  TakeAverager averager_;
  GaussianSmoother smoother_;
  std::vector<DemodulatedFrame> takes_;
  DemodulatedFrame mean_;
  // 1 / c_j per pixel (j = 1..m; plane 0: 1 / |c_0|), precomputed so the hot loop multiplies.
  std::vector<float> inverse_re_, inverse_im_;
  std::vector<std::uint8_t> status_;
  std::vector<std::uint8_t> valid_;
  std::vector<std::uint8_t> weak_;          // per pixel: measured |b_0| < k·σ(b_0) (scratch)
  std::vector<float> check_;                // per pixel: 0 iff its moments are finite (scratch)
  std::vector<FastBiasBlock> bias_blocks_;  // one per band
  // Status counts per band (summed after the run: the statistics stay exact for any split).
  std::vector<decltype(FrameStatistics::status_counts)> band_counts_;
  std::vector<TakeAverager::Votes> band_votes_;  // outlier votes per band (summed in calibrate)
  std::unique_ptr<BandPool> pool_;               // threads > 1
  // The frame in flight, for the band tasks: set by push() / calibrate() before each run.
  const msgs::RawFrame* raw_ = nullptr;
  msgs::MomentFrame* out_ = nullptr;
  const DemodulatedFrame* mean_in_ = nullptr;  // takes_[0] (one take) or mean_
  const float* variance_ = nullptr;            // σ²(b_0) per pixel of *mean_in_
  bool all_rejected_ = false;
  bool smoothing_ = false;  // step 4 runs on this frame (a second run: its column pass)
  std::uint32_t m_ = 0;
  std::uint32_t collected_ = 0;
  std::uint64_t output_sequence_ = 0;
  msgs::Header first_header_{};
  FrameStatistics statistics_;
  bool prepared_ = false;
};

}  // namespace tofpipe::calibration
