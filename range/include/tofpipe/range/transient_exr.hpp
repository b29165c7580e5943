// Transient image on request (issue 5 §2): the MESE density of every pixel of one MomentFrame
// (seed 000 Eq. 2, Theorem 1) sampled on N time bins, written as one OpenEXR file. Setup-time
// work (allocates, O(N·m) per pixel), never called per frame by the range node's hot path.
//
// Layout: width × height image, one FLOAT channel per bin, named "t0000".."t<N−1>"; bin n covers
// the phases [2πn/N, 2π(n+1)/N), i.e. the ranges [n·U/N, (n+1)·U/N), U = c/(2f) (attributes
// tofpipe.bin_width_m and tofpipe.unambiguous_range_m, as strings).
//   density    : h(φ_n) [moment units per rad] at the bin's start phase (MeseFrameEvaluator);
//   cumulative : H(φ_{n+1}) = light arrived up to the end of bin n [moment units], H(2π) = b₀
//                (mese_cumulative_frame, the analytic integral).
// Biasing as the range stage does (Sec. 4.3). Pixels whose status is not ok / biased are 0.
#pragma once

#include <cstdint>
#include <string>

#include "tofpipe/msgs/moment_frame.hpp"

namespace tofpipe::range {

enum class TransientKind : std::uint8_t { density, cumulative };

struct TransientOptions {
  std::uint32_t bins = 128;  ///< N time bins, 1..4096
  TransientKind kind = TransientKind::density;
  float relative_bias = 4e-3f;  ///< ε / b₀ of the biasing (Sec. 4.3, Sec. 6)
};

/// Writes the transient of `frame` to `path`. Throws std::invalid_argument (bad options or frame)
/// or std::runtime_error (I/O, the path named).
void write_transient_exr(const std::string& path, const msgs::MomentFrame& frame,
                         const TransientOptions& options = {});

}  // namespace tofpipe::range
