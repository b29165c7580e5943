// Internal to tofpipe::bench_suite: one configuration's calibrated frames through the code the
// nodes run (sim::Simulator → calibration::CalibrationPipeline), and the moment noise measured
// on them. Used by the scene sweep (runner.cpp) and the stability maps (stability.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/simulator.hpp"

namespace tofpipe::bench::detail {

/// Camera 0 of `base` with capture order m at base frequency f and the exposure scaled by
/// `exposure_scale`. When the scale is > 1 the full well grows with it and the ADC gets 16 bits
/// (a proportionally deeper well, as if `exposure_scale` sub-exposures were summed on chip), so
/// that the SNR levels above the scene's are not clipped by saturation; the frame rate is lowered
/// when the longer quads no longer fit the frame period. Validates (throws on broken limits).
sim::Scene configure(const sim::Scene& base, std::uint32_t m, double base_frequency_hz,
                     double exposure_scale);

struct CalibratedFrames {
  std::vector<std::unique_ptr<msgs::MomentFrame>> moments;
  std::vector<std::unique_ptr<msgs::GroundTruth>> truths;  ///< of each output frame's first take
  double zeroth_moment_gain = 0;
};

/// Records the calibration table of `scene`'s camera (sim/scenes/calibration.yaml's Dirac seen by
/// it at the capture's exposure; below scale 1 its weight is divided by the scale, so the table
/// never has fewer electrons than at the scene's own exposure),
/// then renders `frames` output frames of camera.capture.takes takes through the
/// CalibrationPipeline (smoothing σ [px]). `rendered`: a prepared Simulator of the same scene
/// (the render is reused) or null. Throws std::runtime_error when the table does not validate or
/// a frame is rejected.
CalibratedFrames calibrate_frames(const sim::Scene& scene, const sim::Simulator* rendered,
                                  double exposure_scale, std::uint32_t calibration_takes,
                                  std::uint32_t frames, float smoothing_sigma_px,
                                  const char* source_dir);

/// Moment noise from two independent output frames a, b of a static scene: per pixel and
/// harmonic d²_j(p) = |b_j^a − b_j^b|² / 2 estimates σ_j²(p) = E|n_j|² (complex).
struct NoiseEstimate {
  double sigma = 0;           ///< √ mean σ_j² over the mask and j = 1..m (per complex moment)
  std::vector<double> ratio;  ///< ρ_j = σ_1/σ_j, j = 1..m (mean σ_j² over the mask)
  double snr_median = 0;      ///< median over the mask of |b_1^b(p)| / σ_1(p), σ_1(p) from
                              ///< the 3×3 neighbourhood's d²_1 (masked)
};
NoiseEstimate measure_noise(const msgs::MomentFrame& a, const msgs::MomentFrame& b,
                            const std::vector<std::uint8_t>& mask);

}  // namespace tofpipe::bench::detail
