// Small predicates of the scene data model (scene.hpp).
#include "tofpipe/sim/scene.hpp"

namespace tofpipe::sim {

bool Motion::is_static() const noexcept {
  return velocity_mps == glm::dvec3(0.0) && angular_velocity_radps == glm::dvec3(0.0);
}

bool Scene::is_static() const noexcept {
  for (const auto& c : cameras)
    if (!c.motion.is_static()) return false;
  for (const auto& o : objects)
    if (!o.motion.is_static()) return false;
  return true;
}

}  // namespace tofpipe::sim
