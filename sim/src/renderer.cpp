// Light transport of one camera (renderer.hpp; formulas and approximations in
// docs/sim-light-transport.md). Per pixel:
//   1. the pixel ray (pinhole, OpenCV pixel-centre convention) finds the first surface; a mirror
//      reflects it (up to kMaxMirrorBounces) until a diffuse surface B is hit;
//   2. direct and image-method returns from every light to B are analytic Diracs / EMGs;
//   3. diffuse interreflection light → A → B: cosine-weighted hemisphere sampling at B with
//      next-event estimation at A, quasi-Monte Carlo (R2 sequence, per-pixel random shift),
//      until the relative standard error meets RenderSpec::indirect_noise_target;
//   4. fog single scattering along the first ray segment, stratified in t;
//   continuous parts are binned per pixel and light, then gathered into the dense image.
// Rows are distributed over std::threads; every random number derives from (seed, camera, pixel)
// so the result is bit-identical for any thread count.
#include "tofpipe/sim/renderer.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <mutex>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <glm/geometric.hpp>

#include "format_text.hpp"
#include "geometry.hpp"
#include "tofpipe/sim/transient_cube.hpp"

namespace tofpipe::sim {

using detail::Hit;
using detail::kNoPrimitive;
using detail::Primitive;
using detail::SceneGeometry;

namespace {

constexpr std::uint32_t kMaxMirrorBounces = 2;      // camera side and light side each [1]
constexpr std::uint32_t kFogSamples = 64;           // stratified samples per pixel and light [1]
constexpr std::uint32_t kMinIndirectSamples = 256;  // before the noise target is tested [1]
constexpr std::uint32_t kReplicates = 16;           // independent RQMC sequences per pixel [1]
constexpr double kTestGrowth = 1.25;  // noise tests at rounds growing by this factor [1]
constexpr std::uint32_t kZeroIndirectSamples = 256;  // all zero after these: nothing to find [1]
constexpr std::uint32_t kMaxPixelBins = 2048;        // per pixel and light; later bins fold in [1]
constexpr std::uint32_t kMaxImageBins = 4096;        // image bin range; later bins fold in [1]
constexpr double kPi = std::numbers::pi;

std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double unit_double(std::uint64_t& state) noexcept {
  return double(splitmix64(state) >> 11) * 0x1.0p-53;  // [0, 1)
}

struct LightState {
  glm::dvec3 position{0.0}, axis{0, 0, 1}, velocity{0.0};
  double power = 0;
  double cos_half_angle = 0;  // cone test: dot(direction, axis) >= this
  bool near_camera = false;   // fog sampling ∝ 1/t² (the light's own 1/d² singularity)
};

struct CameraState {
  glm::dvec3 position{0.0}, velocity{0.0}, angular_velocity{0.0};
  glm::dquat orientation{1, 0, 0, 0};
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

struct ContinuousSample {
  double path_length_m;
  double weight;  // already divided by the sample count
  std::uint8_t light;
};

struct Span {
  std::uint32_t x;
  std::uint8_t light;
  std::int64_t first_bin;  // absolute: floor(L / ΔL)
  std::uint32_t offset, count;
};

struct RowOutput {
  std::vector<PathReturn> returns;
  std::vector<std::uint32_t> return_count;
  std::vector<Span> spans;
  std::vector<float> values;
  std::vector<float> first_range, radial_velocity, direct, indirect;
  std::uint64_t direct_returns = 0, mirror_returns = 0, indirect_samples = 0, medium_samples = 0;
};

struct Spread {  // EMG parameters accumulated along a path
  double sigma2 = 0, decay = 0;
  void add_glossy(double roughness, double a, double b, double cosine) noexcept {
    // Small-slope glossy image (docs/sim-light-transport.md): extra path 2h(α∥² + cos²θ α⊥²),
    // h = ab/(a+b), slopes α ~ N(0, σ²); matched by an EMG of equal mean and variance.
    if (roughness <= 0.0 || a + b <= 0.0) return;
    const double h = a * b / (a + b);
    const double s2 = roughness * roughness;
    const double c2 = cosine * cosine;
    decay += 2.0 * h * s2 * (1.0 + c2);
    const double g = 2.0 * h * s2 * (1.0 - c2);
    sigma2 += g * g;
  }
};

double henyey_greenstein(double g, double cosine) noexcept {
  const double denom = 1.0 + g * g - 2.0 * g * cosine;
  return (1.0 - g * g) / (4.0 * kPi * denom * std::sqrt(denom));  // [1/sr]
}

void orthonormal_basis(const glm::dvec3& n, glm::dvec3& t, glm::dvec3& b) noexcept {
  // Duff et al. 2017, "Building an orthonormal basis, revisited".
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z);
  const double bb = n.x * n.y * a;
  t = glm::dvec3(1.0 + sign * n.x * n.x * a, sign * bb, -sign * n.x);
  b = glm::dvec3(bb, sign + n.y * n.y * a, -n.y);
}

std::string object_label(const Scene& scene, std::size_t i) {
  return detail::format_text("scene '{}': objects[{}] ('{}')", scene.name, i,
                             scene.objects[i].name);
}

}  // namespace

struct Renderer::Impl {
  Scene scene;
  std::uint32_t camera = 0;
  bool has_mirrors = false;
  bool has_fog = false;
  bool interreflection = false;
  double sigma_t = 0;  // extinction σ_s + σ_a [1/m]
  std::optional<TransientCube> cube;
  std::uint8_t cube_light = 0;
  RenderStatistics stats;
  std::uint32_t thread_count = 0;

  // Per render().
  double time_s = 0;
  SceneGeometry geometry;
  CameraState cam;
  std::vector<LightState> lights;
  std::vector<std::uint32_t> mirrors;  // primitive indices

  void validate_and_prepare();
  void prepare_frame(double t);
  void render_row(std::uint32_t y, RowOutput& row,
                  std::vector<ContinuousSample>& samples) const noexcept;
  void render_pixel(std::uint32_t x, std::uint32_t y, RowOutput& row,
                    std::vector<ContinuousSample>& samples) const noexcept;
  void fog_segment(const glm::dvec3& origin, const glm::dvec3& d, double t_end, std::uint64_t& rng,
                   std::vector<ContinuousSample>& samples, RowOutput& row) const noexcept;
  void bin_samples(std::uint32_t x, std::vector<ContinuousSample>& samples,
                   RowOutput& row) const noexcept;
  void render_synthetic(TransientImage& out) const;
  double attenuation(double length) const noexcept {
    return sigma_t > 0.0 ? std::exp(-sigma_t * length) : 1.0;
  }
};

void Renderer::Impl::validate_and_prepare() {
  const auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (camera >= scene.cameras.size())
    fail(detail::format_text("scene '{}': camera index {} out of range ({} cameras)", scene.name,
                             camera, scene.cameras.size()));
  const CameraSpec& c = scene.cameras[camera];
  const std::string cl =
      detail::format_text("scene '{}': cameras[{}] ('{}')", scene.name, camera, c.name);
  if (c.width == 0 || c.height == 0)
    fail(detail::format_text("{}: resolution {}x{} must be positive", cl, c.width, c.height));
  if (c.intrinsics.fx == 0.0 && !(c.intrinsics.fov_deg > 0.0 && c.intrinsics.fov_deg < 180.0))
    fail(detail::format_text("{}.intrinsics.fov_deg = {}: must lie in (0, 180)", cl,
                             c.intrinsics.fov_deg));
  if (!(c.intrinsics.fx >= 0.0) || !(c.intrinsics.fy >= 0.0) || !std::isfinite(c.intrinsics.fx) ||
      !std::isfinite(c.intrinsics.fy))
    fail(detail::format_text("{}.intrinsics: fx = {}, fy = {} must be finite and >= 0", cl,
                             c.intrinsics.fx, c.intrinsics.fy));
  // A zero (or non-finite) quaternion would turn every ray of the camera / light / object into NaN.
  const auto check_orientation = [&](const glm::dquat& q, const std::string& what) {
    const double norm = glm::length(q);
    if (!(norm > 1e-9) || !std::isfinite(norm))
      fail(detail::format_text("{}.pose.orientation = ({}, {}, {}, {}): not a rotation", what, q.w,
                               q.x, q.y, q.z));
  };
  check_orientation(c.pose.orientation, cl);
  if (scene.lights.size() > 256)
    fail(detail::format_text("scene '{}': {} lights, at most 256 (PathReturn::light is 8 bit)",
                             scene.name, scene.lights.size()));
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const LightSpec& l = scene.lights[i];
    const std::string ll =
        detail::format_text("scene '{}': lights[{}] ('{}')", scene.name, i, l.name);
    if (!(l.power >= 0.0) || !std::isfinite(l.power))
      fail(detail::format_text("{}.power = {}: must be finite and >= 0", ll, l.power));
    if (!(l.beam_half_angle_deg > 0.0 && l.beam_half_angle_deg <= 180.0))
      fail(detail::format_text("{}.beam_half_angle_deg = {}: must lie in (0, 180]", ll,
                               l.beam_half_angle_deg));
    if (!l.colocated) check_orientation(l.pose.orientation, ll);
    if (l.colocated && (l.device < 0 || std::size_t(l.device) >= scene.cameras.size()))
      fail(detail::format_text("{}.device = {}: a colocated light needs a camera (scene has {})",
                               ll, l.device, scene.cameras.size()));
  }
  for (std::size_t i = 0; i < scene.materials.size(); ++i) {
    const MaterialSpec& m = scene.materials[i];
    const std::string ml =
        detail::format_text("scene '{}': materials[{}] ('{}')", scene.name, i, m.name);
    if (!(m.albedo >= 0.0 && m.albedo <= 1.0))
      fail(detail::format_text("{}.albedo = {}: must lie in [0, 1]", ml, m.albedo));
    if (!(m.reflectance >= 0.0 && m.reflectance <= 1.0))
      fail(detail::format_text("{}.reflectance = {}: must lie in [0, 1]", ml, m.reflectance));
    if (!(m.roughness_rad >= 0.0 && m.roughness_rad < 0.5 * kPi))
      fail(
          detail::format_text("{}.roughness_rad = {}: must lie in [0, pi/2)", ml, m.roughness_rad));
    if (m.subsurface && (!(m.subsurface->sigma_m >= 0.0) || !(m.subsurface->decay_m >= 0.0)))
      fail(detail::format_text("{}.subsurface: sigma_m = {}, decay_m = {} must be >= 0", ml,
                               m.subsurface->sigma_m, m.subsurface->decay_m));
  }
  double max_albedo = 0;
  std::size_t diffuse_objects = 0;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    if (o.material >= scene.materials.size())
      fail(detail::format_text("{}.material = {}: no such material ({} materials)",
                               object_label(scene, i), o.material, scene.materials.size()));
    check_orientation(o.pose.orientation, object_label(scene, i));
    const MaterialSpec& m = scene.materials[o.material];
    if (m.kind == MaterialKind::mirror) {
      if (o.shape == ShapeKind::sphere)
        fail(
            detail::format_text("{}: material '{}' is a mirror, but mirrors must be planar (plane, "
                                "rectangle, box), not a sphere",
                                object_label(scene, i), m.name));
      has_mirrors = true;
    } else {
      max_albedo = std::max(max_albedo, m.albedo);
      ++diffuse_objects;
    }
    if ((o.shape == ShapeKind::rectangle && !(o.size.x > 0.0 && o.size.y > 0.0)) ||
        (o.shape == ShapeKind::box && !(o.size.x > 0.0 && o.size.y > 0.0 && o.size.z > 0.0)))
      fail(detail::format_text("{}.size = ({}, {}, {}): must be positive", object_label(scene, i),
                               o.size.x, o.size.y, o.size.z));
    if (o.shape == ShapeKind::sphere && !(o.radius > 0.0))
      fail(detail::format_text("{}.radius = {}: must be positive", object_label(scene, i),
                               o.radius));
  }
  const RenderSpec& r = scene.render;
  if (!(r.bin_width_m > 0.0) || !std::isfinite(r.bin_width_m))
    fail(detail::format_text("scene '{}': render.bin_width_m = {}: must be positive", scene.name,
                             r.bin_width_m));
  if (scene.medium) {
    const MediumSpec& m = *scene.medium;
    if (!(m.scattering_per_m >= 0.0) || !(m.absorption_per_m >= 0.0) ||
        !std::isfinite(m.scattering_per_m + m.absorption_per_m))
      fail(detail::format_text(
          "scene '{}': medium scattering_per_m = {}, absorption_per_m = {}: must be "
          "finite and >= 0",
          scene.name, m.scattering_per_m, m.absorption_per_m));
    if (!(m.anisotropy > -1.0 && m.anisotropy < 1.0))
      fail(detail::format_text("scene '{}': medium.anisotropy = {}: must lie in (-1, 1)",
                               scene.name, m.anisotropy));
    sigma_t = m.scattering_per_m + m.absorption_per_m;
    has_fog = m.scattering_per_m > 0.0;
  }
  // Interreflection needs a light, some albedo, and a surface that sees another one: two diffuse
  // objects, or one box or sphere (from inside, their surface sees itself).
  const bool can_see_other =
      diffuse_objects >= 2 ||
      std::any_of(scene.objects.begin(), scene.objects.end(), [](const ObjectSpec& o) {
        return o.shape == ShapeKind::box || o.shape == ShapeKind::sphere;
      });
  interreflection =
      r.max_bounces >= 1 && max_albedo > 0.0 && can_see_other && !scene.lights.empty();
  if (interreflection && (!(r.indirect_noise_target > 0.0) || r.max_samples == 0))
    fail(
        detail::format_text("scene '{}': render.indirect_noise_target = {} must be > 0 and "
                            "render.max_samples = {} >= 1",
                            scene.name, r.indirect_noise_target, r.max_samples));

  if (scene.transient_cube && scene.transient_cube->camera == camera) {
    TransientCubeSpec spec = *scene.transient_cube;
    std::filesystem::path path(spec.path);
    if (path.is_relative() && !scene.source_path.empty()) {
      const auto beside = std::filesystem::path(scene.source_path).parent_path() / path;
      if (std::filesystem::exists(beside)) path = beside;
    }
    cube = read_transient_cube(path.string(), spec.format);
    if (cube->width != c.width || cube->height != c.height)
      fail(detail::format_text("{}: transient cube '{}' is {}x{}, the camera {}x{}", cl,
                               path.string(), cube->width, cube->height, c.width, c.height));
    if (!(spec.bin_width_m > 0.0))
      fail(detail::format_text("scene '{}': transient_cube.bin_width_m = {}: must be positive",
                               scene.name, spec.bin_width_m));
    // The cube is the response to this camera's own light (the first light it modulates).
    for (std::size_t i = 0; i < scene.lights.size(); ++i)
      if (scene.lights[i].device == std::int32_t(camera)) {
        cube_light = std::uint8_t(i);
        break;
      }
  }
}

void Renderer::Impl::prepare_frame(double t) {
  time_s = t;
  geometry.build(scene, t);
  mirrors.clear();
  for (std::uint32_t i = 0; i < geometry.primitives().size(); ++i)
    if (geometry.primitives()[i].mirror) mirrors.push_back(i);

  const CameraSpec& c = scene.cameras[camera];
  const Pose pose = detail::pose_at(c.pose, c.motion, t);
  cam.position = pose.position;
  cam.orientation = pose.orientation;
  cam.velocity = detail::point_velocity(c.motion, pose.position, t);
  cam.angular_velocity = c.motion.angular_velocity_radps;
  // fx = 0: from the horizontal field of view, square pixels. Principal point 0,0 (both unset):
  // the image centre in OpenCV's convention (pixel centres at integer coordinates).
  cam.fx = c.intrinsics.fx > 0.0
               ? c.intrinsics.fx
               : 0.5 * c.width / std::tan(0.5 * c.intrinsics.fov_deg * kPi / 180.0);
  cam.fy = c.intrinsics.fy > 0.0 ? c.intrinsics.fy : cam.fx;
  const bool centred = c.intrinsics.cx == 0.0 && c.intrinsics.cy == 0.0;
  cam.cx = centred ? 0.5 * (double(c.width) - 1.0) : c.intrinsics.cx;
  cam.cy = centred ? 0.5 * (double(c.height) - 1.0) : c.intrinsics.cy;

  lights.assign(scene.lights.size(), LightState{});
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const LightSpec& spec = scene.lights[i];
    LightState& l = lights[i];
    if (spec.colocated) {
      const CameraSpec& dev = scene.cameras[std::size_t(spec.device)];
      const Pose dp = detail::pose_at(dev.pose, dev.motion, t);
      l.position = dp.position;
      l.axis = dp.orientation * glm::dvec3(0, 0, 1);
      l.velocity = detail::point_velocity(dev.motion, dp.position, t);
    } else {
      l.position = spec.pose.position;
      l.axis = glm::normalize(spec.pose.orientation * glm::dvec3(0, 0, 1));
    }
    l.power = spec.power;
    l.cos_half_angle =
        spec.beam_half_angle_deg >= 180.0 ? -2.0 : std::cos(spec.beam_half_angle_deg * kPi / 180.0);
    l.near_camera = glm::length(l.position - cam.position) < 1.0;
  }
}

void Renderer::Impl::fog_segment(const glm::dvec3& origin, const glm::dvec3& d, double t_end,
                                 std::uint64_t& rng, std::vector<ContinuousSample>& samples,
                                 RowOutput& row) const noexcept {
  // Single scattering: L_fog = ∫ σ_s p_HG(cos) · P/d_l² · e^{−σ_t (d_l + t)} V dt  [a.u.],
  // path length d_l + t. Stratified in t (uniform, or ∝ 1/t² for a light at the camera, whose
  // own 1/d_l² then cancels).
  const double t0 = kFogNearClipM;
  if (!(t_end > t0)) return;
  const MediumSpec& m = *scene.medium;
  for (std::size_t li = 0; li < lights.size(); ++li) {
    const LightState& l = lights[li];
    if (l.power <= 0.0) continue;
    const double jitter = unit_double(rng);
    const double inv0 = 1.0 / t0, inv1 = 1.0 / t_end;
    for (std::uint32_t k = 0; k < kFogSamples; ++k) {
      const double u = (k + jitter) / kFogSamples;
      double t, pdf;
      if (l.near_camera) {
        t = 1.0 / (inv0 - u * (inv0 - inv1));
        pdf = 1.0 / (t * t * (inv0 - inv1));
      } else {
        t = t0 + u * (t_end - t0);
        pdf = 1.0 / (t_end - t0);
      }
      const glm::dvec3 x = origin + t * d;
      const glm::dvec3 from_light = x - l.position;
      const double dl = glm::length(from_light);
      if (dl <= 1e-9) continue;
      const glm::dvec3 w_in = from_light / dl;
      if (glm::dot(w_in, l.axis) < l.cos_half_angle) continue;
      if (geometry.occluded(x, l.position, kNoPrimitive, kNoPrimitive)) continue;
      const double f = m.scattering_per_m * henyey_greenstein(m.anisotropy, glm::dot(w_in, -d)) *
                       l.power / (dl * dl) * attenuation(dl + t);
      const double w = f / (pdf * kFogSamples);
      samples.push_back({dl + t, w, std::uint8_t(li)});
    }
    row.medium_samples += kFogSamples;
  }
}

void Renderer::Impl::bin_samples(std::uint32_t x, std::vector<ContinuousSample>& samples,
                                 RowOutput& row) const noexcept {
  if (samples.empty()) return;
  const double bw = scene.render.bin_width_m;
  for (std::size_t li = 0; li < lights.size(); ++li) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& s : samples)
      if (s.light == li && s.weight != 0.0) {
        lo = std::min(lo, s.path_length_m);
        hi = std::max(hi, s.path_length_m);
      }
    if (!(lo <= hi)) continue;
    Span span;
    span.x = x;
    span.light = std::uint8_t(li);
    span.first_bin = std::int64_t(std::floor(lo / bw));
    const std::int64_t last = std::int64_t(std::floor(hi / bw));
    span.count = std::uint32_t(std::min<std::int64_t>(last - span.first_bin + 1, kMaxPixelBins));
    span.offset = std::uint32_t(row.values.size());
    row.values.resize(row.values.size() + span.count, 0.0f);
    // Accumulate in double, then store: the per-bin sums do not depend on the thread count.
    for (const auto& s : samples) {
      if (s.light != li || s.weight == 0.0) continue;
      const std::int64_t b = std::int64_t(std::floor(s.path_length_m / bw)) - span.first_bin;
      const std::size_t slot = std::size_t(std::min<std::int64_t>(b, span.count - 1));
      row.values[span.offset + slot] += float(s.weight);
    }
    row.spans.push_back(span);
  }
  samples.clear();
}

void Renderer::Impl::render_pixel(std::uint32_t x, std::uint32_t y, RowOutput& row,
                                  std::vector<ContinuousSample>& samples) const noexcept {
  const CameraSpec& cs = scene.cameras[camera];
  std::uint64_t rng = scene.render.seed ^ (0xA0761D6478BD642Full * (camera + 1));
  rng ^= splitmix64(rng) + (std::uint64_t(y) * cs.width + x);
  splitmix64(rng);

  const auto& prims = geometry.primitives();
  const glm::dvec3 optical((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
  glm::dvec3 d = glm::normalize(cam.orientation * optical);
  glm::dvec3 d_rate = glm::cross(cam.angular_velocity, d);  // (1/s) of the world direction
  glm::dvec3 origin = cam.position, origin_rate = cam.velocity;

  float& first_range = row.first_range[x];
  float& radial_velocity = row.radial_velocity[x];
  float& direct_sum = row.direct[x];
  float& indirect_sum = row.indirect[x];
  std::uint32_t& count = row.return_count[x];

  // Rate of the ray parameter s at a moving surface: the hit point p = o + s d stays on the
  // surface, (ṗ − v_surface)·n = 0 with ṗ = ȯ + ṡ d + s ḋ (first order exact for rigid motion).
  const auto ray_rate = [&](const Hit& h, double s, const glm::dvec3& o_rate, const glm::dvec3& dir,
                            const glm::dvec3& dir_rate) {
    const ObjectSpec& obj = scene.objects[prims[h.primitive].object];
    if (obj.motion.is_static() && o_rate == glm::dvec3(0.0) && dir_rate == glm::dvec3(0.0))
      return 0.0;
    const glm::dvec3 vs = detail::point_velocity(obj.motion, h.point, time_s);
    double dn = glm::dot(dir, h.normal);
    if (std::abs(dn) < 1e-6) dn = std::copysign(1e-6, dn);  // grazing: bounded, not infinite
    return glm::dot(vs - o_rate - s * dir_rate, h.normal) / dn;
  };

  Hit hit;
  const bool any =
      geometry.intersect(origin, d, std::numeric_limits<double>::infinity(), kNoPrimitive, hit);
  if (has_fog) {
    double t_end = any ? hit.distance : std::min(100.0, std::log(1e4) / (2.0 * sigma_t));
    fog_segment(origin, d, t_end, rng, samples, row);
  }
  if (any) {
    first_range = float(hit.distance);
    radial_velocity = float(-ray_rate(hit, hit.distance, origin_rate, d, d_rate));
  }

  // Camera-side mirror chain, unfolded: a virtual camera at `origin` looking along `d`.
  bool have_b = any;
  double s_total = any ? hit.distance : 0.0;
  double mirror_factor = 1.0;
  std::uint32_t camera_bounces = 0;
  Spread camera_spread;
  while (have_b && prims[hit.primitive].mirror) {
    const MaterialSpec& mm = scene.materials[prims[hit.primitive].material];
    const glm::dvec3 n = hit.normal;
    const double dn = glm::dot(d, n);
    if (dn >= 0.0 || camera_bounces == kMaxMirrorBounces) {  // back of a mirror absorbs
      have_b = false;
      break;
    }
    mirror_factor *= mm.reflectance;
    ++camera_bounces;
    origin = detail::reflect_point(origin, hit.point, n);
    origin_rate = detail::reflect_vector(origin_rate, n);
    const glm::dvec3 d_new = detail::reflect_vector(d, n);
    d_rate = detail::reflect_vector(d_rate, n);
    Hit next;
    if (!geometry.intersect(hit.point, d_new, std::numeric_limits<double>::infinity(),
                            hit.primitive, next)) {
      have_b = false;
      break;
    }
    camera_spread.add_glossy(mm.roughness_rad, s_total, next.distance, -dn);
    s_total += next.distance;
    hit = next;
    d = d_new;
  }

  if (have_b) {
    const Primitive& bp = prims[hit.primitive];
    const MaterialSpec& bm = scene.materials[bp.material];
    const glm::dvec3 b = hit.point;
    const glm::dvec3 nb = glm::dot(hit.normal, d) < 0.0 ? hit.normal : -hit.normal;
    const double s_rate = ray_rate(hit, s_total, origin_rate, d, d_rate);
    const glm::dvec3 b_rate = origin_rate + s_rate * d + s_total * d_rate;
    Spread surface = camera_spread;
    if (bm.subsurface) {
      surface.sigma2 += bm.subsurface->sigma_m * bm.subsurface->sigma_m;
      surface.decay += bm.subsurface->decay_m;
    }
    const double lambert = bm.albedo / kPi;

    const auto emit = [&](std::size_t li, double path, double weight, double rate,
                          const Spread& spread, std::uint32_t bounces) {
      PathReturn r;
      r.path_length_m = float(path);
      r.weight = float(weight);
      r.path_rate_mps = float(rate);
      r.sigma_m = float(std::sqrt(spread.sigma2));
      r.decay_m = float(spread.decay);
      r.kind = (spread.sigma2 > 0.0 || spread.decay > 0.0) ? ReturnKind::emg : ReturnKind::dirac;
      r.light = std::uint8_t(li);
      r.bounces = std::uint8_t(bounces);
      row.returns.push_back(r);
      ++count;
      if (bounces == 0) {
        direct_sum += float(weight);
        ++row.direct_returns;
      } else {
        indirect_sum += float(weight);
        ++row.mirror_returns;
      }
    };

    for (std::size_t li = 0; li < lights.size() && bm.albedo > 0.0; ++li) {
      const LightState& l = lights[li];
      if (l.power <= 0.0) continue;
      // Direct: w = P ρ/π cos θ_i / d_l² (scene.hpp), L = d_l + s.
      {
        const glm::dvec3 to_light = l.position - b;
        const double dl = glm::length(to_light);
        const double cos_i = dl > 0.0 ? glm::dot(nb, to_light) / dl : 0.0;
        if (cos_i > 0.0 && glm::dot(-to_light / dl, l.axis) >= l.cos_half_angle &&
            !geometry.occluded(b, l.position, hit.primitive, kNoPrimitive)) {
          const double w =
              l.power * lambert * cos_i / (dl * dl) * mirror_factor * attenuation(dl + s_total);
          const double rate = glm::dot(-to_light / dl, b_rate - l.velocity) + s_rate;
          emit(li, dl + s_total, w, rate, surface, camera_bounces);
        }
      }
      if (!has_mirrors) continue;
      // Image method: chains (m1) and (m1, m2), light → m1 → (m2) → B.
      for (std::size_t i1 = 0; i1 < mirrors.size(); ++i1) {
        for (std::size_t i2 = 0; i2 <= mirrors.size(); ++i2) {
          if (i2 == i1) continue;
          std::uint32_t chain[2] = {mirrors[i1], kNoPrimitive};
          std::uint32_t k_len = 1;
          if (i2 < mirrors.size()) {
            chain[1] = mirrors[i2];
            k_len = 2;
          }
          glm::dvec3 image[3] = {l.position, {}, {}};
          glm::dvec3 image_rate[3] = {l.velocity, {}, {}};
          bool valid = true;
          for (std::uint32_t k = 0; k < k_len && valid; ++k) {
            const Primitive& mp = prims[chain[k]];
            if (glm::dot(image[k] - mp.centre, mp.normal) <= 0.0) valid = false;
            image[k + 1] = detail::reflect_point(image[k], mp.centre, mp.normal);
            image_rate[k + 1] = detail::reflect_vector(image_rate[k], mp.normal);
          }
          const Primitive& last = prims[chain[k_len - 1]];
          if (!valid || glm::dot(b - last.centre, last.normal) <= 0.0) continue;
          // Trace back from B towards the images: reflection points x_k on each aperture.
          glm::dvec3 xs[2];
          glm::dvec3 target = b;
          for (std::int32_t k = std::int32_t(k_len) - 1; k >= 0 && valid; --k) {
            if (!geometry.crosses(chain[k], target, image[k + 1], xs[k])) valid = false;
            target = xs[k];
          }
          if (!valid) continue;
          // The light must arrive at m2 from its front side.
          if (k_len == 2 && glm::dot(xs[0] - prims[chain[1]].centre, prims[chain[1]].normal) <= 0.0)
            continue;
          const glm::dvec3 to_x = xs[k_len - 1] - b;
          const double to_x_len = glm::length(to_x);
          const double cos_b = glm::dot(nb, to_x) / to_x_len;
          if (!(cos_b > 0.0)) continue;
          const glm::dvec3 beam = glm::normalize(xs[0] - l.position);
          if (glm::dot(beam, l.axis) < l.cos_half_angle) continue;
          if (geometry.occluded(b, xs[k_len - 1], hit.primitive, chain[k_len - 1])) continue;
          if (k_len == 2 && geometry.occluded(xs[1], xs[0], chain[1], chain[0])) continue;
          if (geometry.occluded(xs[0], l.position, chain[0], kNoPrimitive)) continue;
          const double unfolded = glm::length(b - image[k_len]);
          double reflectance = 1.0;
          Spread spread = surface;
          for (std::uint32_t k = 0; k < k_len; ++k) {
            const Primitive& mp = prims[chain[k]];
            const MaterialSpec& mm = scene.materials[mp.material];
            reflectance *= mm.reflectance;
            const glm::dvec3 incoming = xs[k] - image[k];
            const double a = glm::length(incoming);
            spread.add_glossy(mm.roughness_rad, a, unfolded - a,
                              std::abs(glm::dot(incoming, mp.normal)) / a);
          }
          const double w = l.power * lambert * cos_b / (unfolded * unfolded) * reflectance *
                           mirror_factor * attenuation(unfolded + s_total);
          const glm::dvec3 u = (b - image[k_len]) / unfolded;
          const double rate = glm::dot(u, b_rate - image_rate[k_len]) + s_rate;
          emit(li, unfolded + s_total, w, rate, spread, camera_bounces + k_len);
        }
      }
    }

    // Interreflection light → A → B (→ … A_n for max_bounces = n): cosine-weighted direction at
    // B (pdf cos θ_B/π), so a one-bounce sample is ρ_B · L_A with
    // L_A = Σ_lights P ρ_A/π cos θ_A,i / d² (next-event estimate), and each further bounce
    // multiplies the throughput by ρ_A.
    // Randomised quasi-Monte Carlo: kReplicates R2 sequences with independent random shifts
    // (Cranley–Patterson), drawn in rounds of one point each; the standard error is the sample
    // standard deviation of the replicate means / √R (Owen 2013, "Monte Carlo theory", ch. 17),
    // which, unlike the per-sample variance, credits the sequence's stratification.
    if (interreflection && bm.albedo > 0.0) {
      constexpr double kR2a = 0.7548776662466927;  // 1/φ₂, φ₂ plastic number (R2 sequence)
      constexpr double kR2b = 0.5698402909980532;  // 1/φ₂²
      const std::uint32_t cap = scene.render.max_samples;
      const std::uint32_t replicates = std::min(kReplicates, cap);
      double shift[kReplicates][2];
      double replicate_sum[kReplicates] = {};
      for (std::uint32_t k = 0; k < replicates; ++k) {
        shift[k][0] = unit_double(rng);
        shift[k][1] = unit_double(rng);
      }
      glm::dvec3 t1, t2;
      orthonormal_basis(nb, t1, t2);
      const std::size_t first_sample = samples.size();
      std::uint32_t n = 0, rounds = 0, next_test = 0;
      const double target = scene.render.indirect_noise_target;
      while (n + replicates <= cap) {
        ++rounds;
        for (std::uint32_t k = 0; k < replicates; ++k) {
          double u1 = shift[k][0] + rounds * kR2a, u2 = shift[k][1] + rounds * kR2b;
          u1 -= std::floor(u1);
          u2 -= std::floor(u2);
          const double r = std::sqrt(u1), phi = 2.0 * kPi * u2;
          const glm::dvec3 dir = glm::normalize(r * std::cos(phi) * t1 + r * std::sin(phi) * t2 +
                                                std::sqrt(std::max(0.0, 1.0 - u1)) * nb);
          // Path continuation: NEE at every diffuse vertex A_1 … A_max_bounces; later
          // directions cosine-sampled from the pixel's stream (pseudo-random: the QMC
          // stratification is spent on the first bounce, where the variance is).
          glm::dvec3 from = b, direction = dir;
          std::uint32_t from_primitive = hit.primitive;
          double throughput = bm.albedo * mirror_factor;  // ρ_B (× camera-side mirrors)
          double travelled = s_total;                     // camera … → from [m]
          for (std::uint32_t bounce = 1; bounce <= scene.render.max_bounces; ++bounce) {
            Hit a;
            if (!geometry.intersect(from, direction, std::numeric_limits<double>::infinity(),
                                    from_primitive, a) ||
                prims[a.primitive].mirror)
              break;
            const MaterialSpec& am = scene.materials[prims[a.primitive].material];
            if (!(am.albedo > 0.0)) break;
            travelled += a.distance;
            const glm::dvec3 na = glm::dot(a.normal, direction) < 0.0 ? a.normal : -a.normal;
            for (std::size_t li = 0; li < lights.size(); ++li) {
              const LightState& l = lights[li];
              if (l.power <= 0.0) continue;
              const glm::dvec3 to_light = l.position - a.point;
              const double dl = glm::length(to_light);
              const double cos_i = glm::dot(na, to_light) / dl;
              if (!(cos_i > 0.0) || glm::dot(-to_light / dl, l.axis) < l.cos_half_angle) continue;
              if (geometry.occluded(a.point, l.position, a.primitive, kNoPrimitive)) continue;
              const double length = dl + travelled;
              const double v =
                  throughput * l.power * am.albedo / kPi * cos_i / (dl * dl) * attenuation(length);
              replicate_sum[k] += v;
              samples.push_back({length, v, std::uint8_t(li)});
            }
            if (bounce == scene.render.max_bounces) break;
            throughput *= am.albedo;  // cosine sampling at A: ρ_A/π · cos / (cos/π)
            glm::dvec3 s1, s2;
            orthonormal_basis(na, s1, s2);
            const double v1 = unit_double(rng), v2 = unit_double(rng);
            const double rr = std::sqrt(v1), ph = 2.0 * kPi * v2;
            direction = glm::normalize(rr * std::cos(ph) * s1 + rr * std::sin(ph) * s2 +
                                       std::sqrt(std::max(0.0, 1.0 - v1)) * na);
            from = a.point;
            from_primitive = a.primitive;
          }
        }
        n += replicates;
        if (n < kMinIndirectSamples || rounds < next_test) continue;
        next_test = std::max(rounds + 1, std::uint32_t(std::ceil(rounds * kTestGrowth)));
        double mean = 0;
        for (std::uint32_t k = 0; k < replicates; ++k) mean += replicate_sum[k] / rounds;
        mean /= replicates;
        if (mean <= 0.0) {
          if (n >= kZeroIndirectSamples) break;
          continue;
        }
        if (replicates < 2) continue;
        double var = 0;
        for (std::uint32_t k = 0; k < replicates; ++k) {
          const double e = replicate_sum[k] / rounds - mean;
          var += e * e;
        }
        var /= (replicates - 1);
        if (std::sqrt(var / replicates) <= target * mean) break;
      }
      for (std::size_t k = first_sample; k < samples.size(); ++k) samples[k].weight /= n;
      row.indirect_samples += n;
    }
  }

  double continuous = 0;
  for (const auto& s : samples) continuous += s.weight;
  indirect_sum += float(continuous);
  bin_samples(x, samples, row);
}

void Renderer::Impl::render_row(std::uint32_t y, RowOutput& row,
                                std::vector<ContinuousSample>& samples) const noexcept {
  const std::uint32_t w = scene.cameras[camera].width;
  row.returns.clear();
  row.spans.clear();
  row.values.clear();
  row.return_count.assign(w, 0);
  row.first_range.assign(w, 0.0f);
  row.radial_velocity.assign(w, 0.0f);
  row.direct.assign(w, 0.0f);
  row.indirect.assign(w, 0.0f);
  for (std::uint32_t x = 0; x < w; ++x) {
    samples.clear();
    render_pixel(x, y, row, samples);
  }
}

void Renderer::Impl::render_synthetic(TransientImage& out) const {
  // Every pixel sees exactly the listed returns from light 0; ground truth: the shortest path is
  // the first surface (range = L/2) and the direct component, the rest indirect.
  const auto& list = scene.synthetic_returns;
  std::size_t first = 0;
  for (std::size_t i = 1; i < list.size(); ++i)
    if (list[i].path_length_m < list[first].path_length_m) first = i;
  double rest = 0;
  for (std::size_t i = 0; i < list.size(); ++i)
    if (i != first) rest += list[i].weight;
  const std::size_t n = out.pixel_count();
  out.returns.reserve(n * list.size());
  for (std::size_t p = 0; p < n; ++p) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      const SyntheticReturnSpec& s = list[i];
      PathReturn r;
      r.path_length_m = float(s.path_length_m);
      r.weight = float(s.weight);
      r.sigma_m = float(s.sigma_m);
      r.decay_m = float(s.decay_m);
      r.kind = (s.sigma_m > 0.0 || s.decay_m > 0.0) ? ReturnKind::emg : ReturnKind::dirac;
      r.light = 0;
      r.bounces = i == first ? 0 : 1;
      out.returns.push_back(r);
    }
    out.return_begin[p + 1] = std::uint32_t(out.returns.size());
    out.first_range_m[p] = float(0.5 * list[first].path_length_m);
    out.direct[p] = float(list[first].weight);
    out.indirect[p] = float(rest);
  }
}

Renderer::Renderer(const Scene& scene, std::uint32_t camera) : impl_(std::make_unique<Impl>()) {
  impl_->scene = scene;
  impl_->camera = camera;
  impl_->validate_and_prepare();
}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

const RenderStatistics& Renderer::statistics() const noexcept {
  return impl_->stats;
}

void Renderer::set_thread_count(std::uint32_t threads) noexcept {
  impl_->thread_count = threads;
}

void Renderer::render(double time_s, TransientImage& out, const ProgressCallback& progress) {
  Impl& im = *impl_;
  const auto start = std::chrono::steady_clock::now();
  const CameraSpec& c = im.scene.cameras[im.camera];
  im.stats = RenderStatistics{};
  if (im.cube) {
    transient_image_from_cube(*im.cube, *im.scene.transient_cube, im.cube_light, out);
    out.time_s = time_s;
    if (progress) progress(1, 1);
    im.stats.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return;
  }
  out.resize(c.width, c.height);
  out.time_s = time_s;
  if (!im.scene.synthetic_returns.empty()) {
    im.render_synthetic(out);
    im.stats.direct_returns = out.returns.size();  // synthetic: every listed return, all pixels
    if (progress) progress(1, 1);
    im.stats.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return;
  }
  im.prepare_frame(time_s);

  const std::uint32_t h = c.height, w = c.width;
  std::vector<RowOutput> rows(h);
  std::atomic<std::uint32_t> next_row{0};
  std::atomic<std::uint32_t> rows_done{0};
  std::mutex mutex;
  std::condition_variable wake;
  const auto worker = [&]() noexcept {
    std::vector<ContinuousSample> samples;
    samples.reserve(std::size_t(im.scene.render.max_samples) *
                        std::max<std::size_t>(1, im.lights.size()) +
                    256);
    for (std::uint32_t y; (y = next_row.fetch_add(1)) < h;) {
      im.render_row(y, rows[y], samples);
      {
        std::lock_guard lock(mutex);
        rows_done.fetch_add(1);
      }
      wake.notify_one();
    }
  };
  const std::uint32_t threads = std::clamp<std::uint32_t>(
      im.thread_count ? im.thread_count : std::thread::hardware_concurrency(), 1u,
      std::min(64u, h));
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (std::uint32_t i = 0; i < threads; ++i) pool.emplace_back(worker);
  {
    // The caller's thread reports progress, so the callback never runs concurrently.
    std::unique_lock lock(mutex);
    std::uint32_t reported = 0;
    while (reported < h) {
      wake.wait(lock, [&] { return rows_done.load() != reported; });
      reported = rows_done.load();
      if (progress) {
        lock.unlock();
        progress(reported, h);
        lock.lock();
      }
    }
  }
  for (auto& t : pool) t.join();

  // Gather rows into the CSR returns and ground truth.
  std::size_t total_returns = 0;
  for (const auto& r : rows) total_returns += r.returns.size();
  out.returns.reserve(total_returns);
  std::int64_t lo = std::numeric_limits<std::int64_t>::max(),
               hi = std::numeric_limits<std::int64_t>::min();
  std::vector<bool> light_has_bins(im.lights.size(), false);
  for (std::uint32_t y = 0; y < h; ++y) {
    const RowOutput& r = rows[y];
    std::size_t k = 0;
    for (std::uint32_t x = 0; x < w; ++x) {
      const std::size_t p = std::size_t(y) * w + x;
      for (std::uint32_t i = 0; i < r.return_count[x]; ++i) out.returns.push_back(r.returns[k++]);
      out.return_begin[p + 1] = std::uint32_t(out.returns.size());
      out.first_range_m[p] = r.first_range[x];
      out.radial_velocity_mps[p] = r.radial_velocity[x];
      out.direct[p] = r.direct[x];
      out.indirect[p] = r.indirect[x];
    }
    for (const Span& s : r.spans) {
      lo = std::min(lo, s.first_bin);
      hi = std::max(hi, s.first_bin + std::int64_t(s.count) - 1);
      light_has_bins[s.light] = true;
    }
    im.stats.direct_returns += r.direct_returns;
    im.stats.mirror_returns += r.mirror_returns;
    im.stats.indirect_samples += r.indirect_samples;
    im.stats.medium_samples += r.medium_samples;
  }
  if (lo <= hi) {
    std::vector<std::int32_t> block_of(im.lights.size(), -1);
    for (std::size_t li = 0; li < im.lights.size(); ++li)
      if (light_has_bins[li]) {
        block_of[li] = std::int32_t(out.bin_lights.size());
        out.bin_lights.push_back(std::uint8_t(li));
      }
    out.bin_width_m = im.scene.render.bin_width_m;
    out.bin_start_m = double(lo) * out.bin_width_m;
    out.bin_count = std::uint32_t(std::min<std::int64_t>(hi - lo + 1, kMaxImageBins));
    const std::size_t pixels = out.pixel_count();
    out.bins.assign(out.bin_lights.size() * pixels * out.bin_count, 0.0f);
    for (std::uint32_t y = 0; y < h; ++y)
      for (const Span& s : rows[y].spans) {
        const std::size_t p = std::size_t(y) * w + s.x;
        float* dst =
            out.bins.data() + (std::size_t(block_of[s.light]) * pixels + p) * out.bin_count;
        for (std::uint32_t j = 0; j < s.count; ++j) {
          const std::int64_t b =
              std::min<std::int64_t>(s.first_bin - lo + j, std::int64_t(out.bin_count) - 1);
          dst[b] += rows[y].values[s.offset + j];
        }
      }
  }
  im.stats.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace tofpipe::sim
