// Finding scene files and cameras the way every front end does (sim node, range node,
// `tofpipe sim`, `tofpipe calibrate`): a path relative to the working directory or else to the
// source tree, a camera by index ("0") or by name ("tof0").
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "tofpipe/sim/scene.hpp"

namespace tofpipe::sim {

/// `path` as given if it exists or is absolute, else `source_root`/`path` if that exists (so the
/// reference scenes work from any directory of a build), else as given (the loader says why).
std::string resolve_source_path(const std::string& path, const std::string& source_root);

/// The camera `name_or_index` names: an all-digit string is an index if it is in range, otherwise
/// the camera of that name. nullopt when there is none.
std::optional<std::uint32_t> find_camera(const Scene& scene,
                                         const std::string& name_or_index) noexcept;

/// As find_camera, else the scene's only camera when it has exactly one (the pipeline nodes: their
/// default camera name need not match a one-camera scene's). nullopt when neither.
std::optional<std::uint32_t> find_camera_or_only(const Scene& scene,
                                                 const std::string& name_or_index) noexcept;

/// "0 = tof0, 1 = tof1": the scene's cameras, for error messages.
std::string camera_list(const Scene& scene);

}  // namespace tofpipe::sim
