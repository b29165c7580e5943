// Colour-mapped 8-bit PNG images (OpenCV's TURBO map, cv::COLORMAP_TURBO) of a float image:
// value v maps to level 255 · (v − min) / (max − min), clamped; pixels outside the mask are black
// (0, 0, 0), which TURBO itself never produces (its darkest entry is (48, 18, 59) RGB).
// OpenCV stays in src/colour_png.cpp.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tofpipe::outputs {

/// The value range the colour map spans, in the image's unit (e.g. [m]).
struct ColourRange {
  float min = 0.0F;
  float max = 1.0F;
};

/// The [low_percent, high_percent] percentiles of the finite values where mask != 0 (an empty
/// mask: every pixel), by nearest rank. {0, 1} when no value qualifies; max > min always (a flat
/// image gets max = min + 1e-6·max(1, |min|)). `scratch` is resized to values.size() (reuse it
/// to avoid allocating).
ColourRange percentile_range(std::span<const float> values, std::span<const std::uint8_t> mask,
                             float low_percent, float high_percent, std::vector<float>& scratch);

/// Writes `values` (width · height, row-major) as a TURBO-mapped PNG. mask empty: every pixel is
/// coloured; non-finite values are black either way. Throws std::invalid_argument for a bad size
/// or range, std::runtime_error naming `path` when the file cannot be written.
void write_colour_png(const std::string& path, std::span<const float> values,
                      std::span<const std::uint8_t> mask, std::uint32_t width, std::uint32_t height,
                      ColourRange range);

}  // namespace tofpipe::outputs
