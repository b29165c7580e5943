// Scene files (sim/scenes/*.yaml, format in docs/sim.md): load and validate. Every error names
// the file, the field path and the value, e.g.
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

/// Loads and validates a scene file. Throws SceneError.
Scene load_scene(const std::string& path);
/// The same from YAML text; `source_name` stands in for the file name in errors.
Scene parse_scene(const std::string& yaml_text, const std::string& source_name,
                  const std::string& base_directory = ".");
/// Validates a scene built in code (the loader calls it too). Throws SceneError.
void validate_scene(const Scene& scene);

}  // namespace tofpipe::sim
