// Scene files (sim/scenes/*.yaml, format and every key in docs/sim-scenes.md): load and validate.
// YAML keys are the field names of scene.hpp in SI units (base_frequency_hz: 23e6); cameras,
// materials are referenced by name; poses take orientation_xyzw, look_at + up or (objects)
// normal + up. Unknown keys are errors. Every error names the file, the field path and the value:
//   <file>: <field.path[i].name>: <problem> (value: <value>)
//   sim/scenes/bad.yaml: objects[2].material: unknown material "steel" (known: wall, mirror)
#pragma once

#include <stdexcept>
#include <string>

#include "tofpipe/sim/scene.hpp"

namespace tofpipe::sim {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads and validates a scene file; relative paths inside it (transient_cube.path) resolve
/// against the file's folder. Throws SceneError (missing file, YAML syntax with line/column,
/// unknown keys, bad values, failed validation).
Scene load_scene(const std::string& path);
/// The same from YAML text; `source_name` stands in for the file name in errors.
Scene parse_scene(const std::string& yaml_text, const std::string& source_name,
                  const std::string& base_directory = ".");
/// Validates a scene built in code (the loader calls it too): ranges of every field, limits of
/// msgs Limits and kMaxLights, modulation limits per camera, references. Errors are prefixed
/// with scene.source_path, or "<scene>" when empty. Throws SceneError.
void validate_scene(const Scene& scene);

}  // namespace tofpipe::sim
