// Organised point clouds as files, written by PCL (libpcl-io 1.13): PCD (binary) or PLY (binary
// little-endian). Fields per point: x, y, z [m] in the camera optical frame (REP-103: x right,
// y down, z forward), intensity (first-return amplitude) [a.u.], confidence [0, 1] — all FLOAT32.
// Decimation k keeps pixels (u, v) with u % k == 0 and v % k == 0, so the cloud stays organised:
// width ⌈W/k⌉ × height ⌈H/k⌉. An invalid pixel is the point (0, 0, 0) with confidence 0 (no NaN
// in any file; the PCD is therefore dense). PCL stays in src/point_cloud_file.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "tofpipe/outputs/output_frame.hpp"

namespace tofpipe::outputs {

enum class CloudFileFormat : std::uint8_t { pcd, ply };

/// Size of the decimated organised cloud: {⌈width/k⌉, ⌈height/k⌉}; k = 0 is treated as 1.
std::pair<std::uint32_t, std::uint32_t> decimated_size(std::uint32_t width, std::uint32_t height,
                                                       std::uint32_t decimation) noexcept;

/// Writes frame's cloud (has_cloud must be set) every `decimation`-th pixel in x and y.
/// Throws std::invalid_argument (no cloud, decimation 0) or std::runtime_error naming `path`.
void write_point_cloud(const std::string& path, const OutputFrame& frame, std::uint32_t decimation,
                       CloudFileFormat format);

}  // namespace tofpipe::outputs
