// <stem>_depth.exr: one frame's images as a float32 OpenEXR file (ZIP), written through
// tofpipe::sim's EXR writer (sim/include/tofpipe/sim/exr_image.hpp). Channels:
//   "range" [m], "amplitude" [a.u.], "confidence" [0, 1], "status" (core::PixelStatus as float);
// string attributes "tofpipe.sequence", "tofpipe.stamp_capture_ns" [ns], "tofpipe.camera".
#pragma once

#include <string>

#include "tofpipe/outputs/output_frame.hpp"

namespace tofpipe::outputs {

/// Throws std::runtime_error naming `path` on failure, std::invalid_argument when the frame holds
/// no range images.
void write_depth_exr(const std::string& path, const OutputFrame& frame, const std::string& camera);

}  // namespace tofpipe::outputs
