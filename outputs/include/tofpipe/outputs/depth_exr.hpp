// <stem>_depth.exr: one frame's images as a float32 OpenEXR file (ZIP), written through
// tofpipe::sim's EXR writer (sim/include/tofpipe/sim/exr_image.hpp): every per-pixel plane of
// the RangeFrame (msgs/RangeFrame.msg). Channels (OpenEXR stores them sorted by name):
//   "range" [m] and "amplitude" [a.u.] of the first return;
//   "direct" [a.u.] (direct, first-return component), "indirect" [a.u.] (global component);
//   "confidence" [0, 1];
//   "range_lower", "range_upper" [m] (Karlsson-Georgiou bounds, seed 000 Sec. 5.2; both equal
//     "range" when the range node's range_interval is off);
//   "return_count" [1] (returns found per pixel; may exceed max_returns, the return<k> layers
//     hold the first max_returns of them);
//   "status" (core::PixelStatus as float);
//   for k = 0 .. max_returns - 1 only (the planes in use): "return<k>.range" [m] and
//     "return<k>.weight" [a.u.] (layer "return<k>", the names of sim's ground-truth EXR).
// Non-finite values are written as 0 (OutputFrame::copy_range). String attributes
// "tofpipe.sequence", "tofpipe.stamp_capture_ns" [ns], "tofpipe.camera", "tofpipe.max_returns"
// (how many return<k> layers the file holds).
#pragma once

#include <string>

#include "tofpipe/outputs/output_frame.hpp"

namespace tofpipe::outputs {

/// Throws std::runtime_error naming `path` on failure, std::invalid_argument when the frame holds
/// no range images or its max_returns exceeds msgs::Limits::MAX_RETURNS.
void write_depth_exr(const std::string& path, const OutputFrame& frame, const std::string& camera);

}  // namespace tofpipe::outputs
