// Which files the file writer makes per written frame: the `formats` parameter, a comma list of
// exr, png, pcd, ply (docs/outputs.md).
#pragma once

#include <string>
#include <string_view>

namespace tofpipe::outputs {

struct OutputFormats {
  bool exr = false;  ///< <stem>_depth.exr: every RangeFrame plane (depth_exr.hpp)
  bool png = false;  ///< <stem>_depth.png and <stem>_amplitude.png (TURBO colour map)
  bool pcd = false;  ///< <stem>_points.pcd (binary)
  bool ply = false;  ///< <stem>_points.ply (binary little-endian)

  bool needs_cloud() const noexcept { return pcd || ply; }
  bool any() const noexcept { return exr || png || pcd || ply; }
  /// "exr,png,pcd" (the canonical order), "" when none.
  std::string to_string() const;
};

/// Parses "exr,png,pcd" (case-sensitive, spaces around names allowed, repeats allowed). Throws
/// std::invalid_argument naming the unknown entry and the choices, or when the list is empty.
OutputFormats parse_output_formats(std::string_view list);

}  // namespace tofpipe::outputs
