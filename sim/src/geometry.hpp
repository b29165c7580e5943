// Internal ray geometry of the renderer (renderer.cpp): the scene's shapes posed at one time as
// flat primitives (rectangles, infinite planes, spheres; a box is six outward rectangles), ray
// intersection, shadow tests and the velocity of a surface point. Not part of the public API.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <glm/vec3.hpp>

#include "tofpipe/sim/scene.hpp"

namespace tofpipe::sim::detail {

inline constexpr std::uint32_t kNoPrimitive = std::numeric_limits<std::uint32_t>::max();

/// The pose of something with `motion` at time t [s] (scene.hpp Motion): rotation
/// exp(ω·t) about `pivot`, then translation by velocity·t.
Pose pose_at(const Pose& pose0, const Motion& motion, double time_s) noexcept;

/// Velocity (m/s) at time t of the world point `p` [m] rigidly attached to something with `motion`:
/// v + ω × (p − (pivot + v·t)) (the rotation centre travels with the translation).
glm::dvec3 point_velocity(const Motion& motion, const glm::dvec3& p, double time_s) noexcept;

/// Reflection of a point in the plane through `q` with unit normal `n`.
inline glm::dvec3 reflect_point(const glm::dvec3& p, const glm::dvec3& q,
                                const glm::dvec3& n) noexcept {
  return p - 2.0 * ((p - q).x * n.x + (p - q).y * n.y + (p - q).z * n.z) * n;
}
/// Reflection of a direction / velocity in a plane of unit normal `n`.
inline glm::dvec3 reflect_vector(const glm::dvec3& d, const glm::dvec3& n) noexcept {
  return d - 2.0 * (d.x * n.x + d.y * n.y + d.z * n.z) * n;
}

enum class PrimitiveKind : std::uint8_t { rectangle, plane, sphere };

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::plane;
  glm::dvec3 centre{0.0};  ///< rectangle/plane: centre point; sphere: centre [m]
  glm::dvec3 u{1, 0, 0}, v{0, 1, 0}, normal{0, 0, 1};  ///< unit axes; normal = u × v (front)
  double half_u = 0, half_v = 0;                       ///< rectangle half sizes [m]
  double radius = 0;                                   ///< sphere [m]
  std::uint32_t object = 0;
  std::uint32_t material = 0;
  bool mirror = false;
};

struct Hit {
  double distance = 0;  ///< ray parameter t of a unit direction [m]
  glm::dvec3 point{0.0};
  glm::dvec3 normal{0.0};  ///< geometric (front / outward) normal, not flipped
  std::uint32_t primitive = kNoPrimitive;
};

/// All primitives of a scene posed at one time; brute-force intersection (scenes hold tens of
/// shapes, and the hot loops touch each primitive once per ray).
class SceneGeometry {
 public:
  void build(const Scene& scene, double time_s);

  /// Nearest hit with distance in (kEpsilon, max_distance), ignoring primitive `skip` (the surface
  /// the ray starts on) when it is planar.
  bool intersect(const glm::dvec3& origin, const glm::dvec3& direction, double max_distance,
                 std::uint32_t skip, Hit& hit) const noexcept;
  /// True if anything except `skip_a`/`skip_b` (when planar) lies strictly between `from` and `to`.
  bool occluded(const glm::dvec3& from, const glm::dvec3& to, std::uint32_t skip_a,
                std::uint32_t skip_b) const noexcept;
  /// Segment from `from` towards `to` crosses primitive `mirror` (plane/rectangle) at `point`.
  bool crosses(std::uint32_t mirror, const glm::dvec3& from, const glm::dvec3& to,
               glm::dvec3& point) const noexcept;

  const std::vector<Primitive>& primitives() const noexcept { return primitives_; }

  static constexpr double kEpsilon = 1e-9;  ///< [m] self-intersection guard

 private:
  bool hit_primitive(const Primitive& p, const glm::dvec3& o, const glm::dvec3& d, double t_max,
                     double& t) const noexcept;
  std::vector<Primitive> primitives_;
};

}  // namespace tofpipe::sim::detail
