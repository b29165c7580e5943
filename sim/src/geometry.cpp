// Ray geometry of the renderer (geometry.hpp).
#include "geometry.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace tofpipe::sim::detail {

namespace {

glm::dquat rotation_of(const Motion& motion, double time_s) noexcept {
  const double rate = glm::length(motion.angular_velocity_radps);
  if (rate == 0.0 || time_s == 0.0) return glm::dquat(1.0, 0.0, 0.0, 0.0);
  return glm::angleAxis(rate * time_s, motion.angular_velocity_radps / rate);
}

}  // namespace

Pose pose_at(const Pose& pose0, const Motion& motion, double time_s) noexcept {
  const glm::dquat r = rotation_of(motion, time_s);
  Pose pose;
  pose.position = r * (pose0.position - motion.pivot) + motion.pivot + motion.velocity_mps * time_s;
  pose.orientation = glm::normalize(r * pose0.orientation);
  return pose;
}

glm::dvec3 point_velocity(const Motion& motion, const glm::dvec3& p, double time_s) noexcept {
  // d/dt [R(t)(p0 − pivot) + pivot + v t] = ω × R(t)(p0 − pivot) + v, and R(t)(p0 − pivot) is
  // p(t) − pivot − v t.
  return motion.velocity_mps +
         glm::cross(motion.angular_velocity_radps, p - motion.pivot - motion.velocity_mps * time_s);
}

void SceneGeometry::build(const Scene& scene, double time_s) {
  primitives_.clear();
  for (std::uint32_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& object = scene.objects[i];
    const Pose pose = pose_at(object.pose, object.motion, time_s);
    const glm::dvec3 ex = pose.orientation * glm::dvec3(1, 0, 0);
    const glm::dvec3 ey = pose.orientation * glm::dvec3(0, 1, 0);
    const glm::dvec3 ez = pose.orientation * glm::dvec3(0, 0, 1);
    const bool mirror = object.material < scene.materials.size() &&
                        scene.materials[object.material].kind == MaterialKind::mirror;
    Primitive p;
    p.object = i;
    p.material = object.material;
    p.mirror = mirror;
    switch (object.shape) {
      case ShapeKind::plane:
        p.kind = PrimitiveKind::plane;
        p.centre = pose.position;
        p.u = ex, p.v = ey, p.normal = ez;
        primitives_.push_back(p);
        break;
      case ShapeKind::rectangle:
        p.kind = PrimitiveKind::rectangle;
        p.centre = pose.position;
        p.u = ex, p.v = ey, p.normal = ez;
        p.half_u = 0.5 * object.size.x, p.half_v = 0.5 * object.size.y;
        primitives_.push_back(p);
        break;
      case ShapeKind::sphere:
        p.kind = PrimitiveKind::sphere;
        p.centre = pose.position;
        p.radius = object.radius;
        primitives_.push_back(p);
        break;
      case ShapeKind::box: {
        // Six faces with outward normals: (normal axis, u axis, v axis, half extents).
        const glm::dvec3 axes[3] = {ex, ey, ez};
        const double half[3] = {0.5 * object.size.x, 0.5 * object.size.y, 0.5 * object.size.z};
        for (int a = 0; a < 3; ++a) {
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          for (double sign : {1.0, -1.0}) {
            Primitive f = p;
            f.kind = PrimitiveKind::rectangle;
            f.normal = sign * axes[a];
            f.centre = pose.position + sign * half[a] * axes[a];
            // u × v = normal keeps the face's front outward.
            f.u = sign * axes[b], f.v = axes[c];
            f.half_u = half[b], f.half_v = half[c];
            primitives_.push_back(f);
          }
        }
        break;
      }
    }
  }
}

bool SceneGeometry::hit_primitive(const Primitive& p, const glm::dvec3& o, const glm::dvec3& d,
                                  double t_max, double& t) const noexcept {
  if (p.kind == PrimitiveKind::sphere) {
    const glm::dvec3 oc = o - p.centre;
    const double b = glm::dot(oc, d);
    const double c = glm::dot(oc, oc) - p.radius * p.radius;
    const double disc = b * b - c;
    if (disc < 0.0) return false;
    const double root = std::sqrt(disc);
    // A ray leaving the sphere's own surface has a root at ~0 (rounding: ~1e-16·r/|b|); the
    // guard scales with the radius so grazing rays do not hit their own origin.
    const double guard = std::max(kEpsilon, 1e-8 * p.radius);
    double candidate = -b - root;
    if (candidate <= guard) candidate = -b + root;
    if (candidate <= guard || candidate >= t_max) return false;
    t = candidate;
    return true;
  }
  const double denom = glm::dot(d, p.normal);
  if (std::abs(denom) < 1e-15) return false;
  const double candidate = glm::dot(p.centre - o, p.normal) / denom;
  if (!(candidate > kEpsilon && candidate < t_max)) return false;
  if (p.kind == PrimitiveKind::rectangle) {
    const glm::dvec3 local = o + candidate * d - p.centre;
    if (std::abs(glm::dot(local, p.u)) > p.half_u || std::abs(glm::dot(local, p.v)) > p.half_v)
      return false;
  }
  t = candidate;
  return true;
}

bool SceneGeometry::intersect(const glm::dvec3& origin, const glm::dvec3& direction,
                              double max_distance, std::uint32_t skip, Hit& hit) const noexcept {
  double best = max_distance;
  std::uint32_t best_index = kNoPrimitive;
  for (std::uint32_t i = 0; i < primitives_.size(); ++i) {
    // A planar primitive cannot be hit again from a point on it; a sphere can (from inside), and
    // its quadratic already discards the root at the origin (t ≤ kEpsilon).
    if (i == skip && primitives_[i].kind != PrimitiveKind::sphere) continue;
    double t = 0;
    if (hit_primitive(primitives_[i], origin, direction, best, t)) {
      best = t;
      best_index = i;
    }
  }
  if (best_index == kNoPrimitive) return false;
  const Primitive& p = primitives_[best_index];
  hit.distance = best;
  hit.point = origin + best * direction;
  hit.normal = p.kind == PrimitiveKind::sphere ? (hit.point - p.centre) / p.radius : p.normal;
  hit.primitive = best_index;
  return true;
}

bool SceneGeometry::occluded(const glm::dvec3& from, const glm::dvec3& to, std::uint32_t skip_a,
                             std::uint32_t skip_b) const noexcept {
  const glm::dvec3 delta = to - from;
  const double length = glm::length(delta);
  if (length <= 2.0 * kEpsilon) return false;
  const glm::dvec3 d = delta / length;
  // Stop a relative hair short of `to` so the surface at the end point does not block itself.
  const double t_max = length * (1.0 - 1e-9) - kEpsilon;
  for (std::uint32_t i = 0; i < primitives_.size(); ++i) {
    if ((i == skip_a || i == skip_b) && primitives_[i].kind != PrimitiveKind::sphere) continue;
    double t = 0;
    if (hit_primitive(primitives_[i], from, d, t_max, t)) return true;
  }
  return false;
}

bool SceneGeometry::crosses(std::uint32_t mirror, const glm::dvec3& from, const glm::dvec3& to,
                            glm::dvec3& point) const noexcept {
  const Primitive& p = primitives_[mirror];
  const glm::dvec3 delta = to - from;
  const double denom = glm::dot(delta, p.normal);
  if (std::abs(denom) < 1e-15) return false;
  const double s = glm::dot(p.centre - from, p.normal) / denom;  // fraction of the segment
  if (!(s > 0.0 && s < 1.0)) return false;
  point = from + s * delta;
  if (p.kind == PrimitiveKind::rectangle) {
    const glm::dvec3 local = point - p.centre;
    if (std::abs(glm::dot(local, p.u)) > p.half_u || std::abs(glm::dot(local, p.v)) > p.half_v)
      return false;
  }
  return true;
}

}  // namespace tofpipe::sim::detail
