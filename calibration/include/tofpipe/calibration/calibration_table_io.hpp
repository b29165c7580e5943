// The calibration table as an OpenEXR file (docs/calibration.md "Table format"): one FLOAT
// channel per moment and part, "c0.re", "c0.im", ..., "c<m>.re", "c<m>.im" (data window =
// sensor size, scanlines, ZIP compression), and header attributes
//   tofpipe.format_version (int, 1), tofpipe.m (int), tofpipe.base_frequency_hz (double),
//   tofpipe.zeroth_moment (string: low_frequency | unmodulated | estimated),
//   tofpipe.zeroth_frequency_hz (double), tofpipe.calibration_path_m (double),
//   tofpipe.takes (int), tofpipe.phase_scheme (int), tofpipe.phase_steps (int).
// Errors throw std::runtime_error naming the file, the channel / attribute and the value.
#pragma once

#include <cstdint>
#include <string>

#include "tofpipe/calibration/calibration_table.hpp"

namespace tofpipe::calibration {

void write_calibration_table(const CalibrationTable& table, const std::string& path);

/// Reads a table as it is in the file (no validation beyond the format).
CalibrationTable read_calibration_table(const std::string& path);

/// Reads, checks the size against the sensor ("calibration table 'f.exr' is 320×240, sensor is
/// 640×480") and validates (dead pixels, NaN): throws std::runtime_error with the report.
CalibrationTable load_calibration_table(const std::string& path, std::uint32_t sensor_width,
                                        std::uint32_t sensor_height,
                                        const TableLimits& limits = {});

}  // namespace tofpipe::calibration
