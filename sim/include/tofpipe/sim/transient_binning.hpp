// A TransientImage (analytic returns + continuous bins) as a dense cube over optical path length,
// for `tofpipe sim render --transient` and for comparing with other transient renderers:
// Diracs land in the bin that contains them, EMGs are integrated over each bin (exact CDF
// differences), continuous bins are redistributed by overlap. Only the lights of camera `camera`
// (LightSpec::device) count: other devices' light is interference, not this camera's transient.
#pragma once

#include <cstdint>

#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/transient.hpp"
#include "tofpipe/sim/transient_cube.hpp"

namespace tofpipe::sim {

struct BinnedTransient {
  TransientCube cube;      ///< [(y·width + x)·bins + t], weight per bin [a.u.]
  double start_m = 0;      ///< optical path length at the start of bin 0 [m]
  double bin_width_m = 0;  ///< [m]
};

/// Bins `image` with bins of `bin_width_m` [m] (> 0) over the path lengths its content covers
/// (EMG tails to 5σ + 12 decay lengths). Setup-time (allocates).
BinnedTransient bin_transient(const TransientImage& image, const Scene& scene, std::uint32_t camera,
                              double bin_width_m);

/// ∫_{-∞}^{x} EMG(L; μ, σ, decay) dL: the cumulative distribution of an exponentially modified
/// Gaussian (Gaussian width σ [m], exponential mean decay [m]); σ = 0 and decay = 0 give a step.
double emg_cdf(double x, double mu, double sigma, double decay) noexcept;

}  // namespace tofpipe::sim
