// Light transport of the renderer (renderer.hpp, docs/sim-light-transport.md), checked against
// independent hand computations:
//   * direct returns: w = P·ρ/π·cos θ_i/d² (scene.hpp photometric scale), L = d_light + d_camera;
//   * image method: the unfolded path through mirror images equals the sum of the folded
//     segments through the reflection points;
//   * one-bounce interreflection vs a midpoint quadrature of the rendering equation
//     E_B = ∫_A L_A cos θ_A cos θ_B / r² dA (Kajiya 1986, one bounce), L_A = P ρ_A/π cos θ_i / d²;
//   * EMG returns: H(ν) = w e^{iκL} e^{−κ²σ²/2}/(1 − iκτ) (transient.hpp) and the numeric
//     Fourier integral of the EMG density;
//   * path rates: dL/dt equals the central difference of rendered path lengths;
//   * fog: attenuation e^{−σ_t L} (Beer–Lambert) and single scattering
//     ∫ σ_s p_HG(θ) P/t² e^{−2σ_t t} dt for a light at the camera.
#include "tofpipe/sim/renderer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "tofpipe/core/conventions.hpp"

namespace tofpipe::sim {
namespace {

constexpr double kPi = std::numbers::pi;

Scene base_scene(std::uint32_t width, std::uint32_t height) {
  Scene s;
  s.name = "renderer_test";
  CameraSpec cam;
  cam.name = "cam";
  cam.width = width;
  cam.height = height;
  cam.intrinsics.fov_deg = 60.0;
  s.cameras.push_back(cam);
  LightSpec light;
  light.name = "emitter";
  light.device = 0;
  light.colocated = true;
  light.power = 2.5;
  s.lights.push_back(light);
  MaterialSpec wall;
  wall.name = "wall";
  wall.albedo = 0.7;
  s.materials.push_back(wall);
  s.render.max_bounces = 0;
  return s;
}

ObjectSpec rectangle(const std::string& name, glm::dvec3 centre, glm::dquat orientation, double sx,
                     double sy, std::uint32_t material) {
  ObjectSpec o;
  o.name = name;
  o.shape = ShapeKind::rectangle;
  o.pose.position = centre;
  o.pose.orientation = orientation;
  o.size = glm::dvec3(sx, sy, 0.0);
  o.material = material;
  return o;
}

ObjectSpec plane(const std::string& name, glm::dvec3 point, glm::dquat orientation,
                 std::uint32_t material) {
  ObjectSpec o;
  o.name = name;
  o.shape = ShapeKind::plane;
  o.pose.position = point;
  o.pose.orientation = orientation;
  o.material = material;
  return o;
}

glm::dquat about_y(double angle) {
  return glm::angleAxis(angle, glm::dvec3(0, 1, 0));
}

/// The pixel ray of the renderer's documented pinhole: fx = (W/2)/tan(fov/2), fy = fx,
/// principal point ((W−1)/2, (H−1)/2), pixel centres at integer coordinates, identity pose.
glm::dvec3 pixel_direction(const Scene& s, double x, double y) {
  const CameraSpec& c = s.cameras[0];
  const double fx = 0.5 * c.width / std::tan(0.5 * c.intrinsics.fov_deg * kPi / 180.0);
  return glm::normalize(
      glm::dvec3((x - 0.5 * (c.width - 1.0)) / fx, (y - 0.5 * (c.height - 1.0)) / fx, 1.0));
}

std::vector<PathReturn> returns_of(const TransientImage& im, std::size_t p) {
  return {im.returns.begin() + im.return_begin[p], im.returns.begin() + im.return_begin[p + 1]};
}

/// 1 ulp of a float at `value`: what a PathReturn's float fields can hold at best.
double float_ulp(double value) {
  const float f = float(value);
  return double(std::nextafter(f, 2.0f * f + 1.0f) - f);
}

// ---- direct ---------------------------------------------------------------------------------

TEST(RendererDirect, PlaneInverseSquareAndCosine) {
  // scene.hpp: w = P ρ/π cos θ_i / d² for a colocated light, L = 2d (d = camera distance).
  for (double tilt : {0.0, 0.5}) {
    for (double distance : {2.0, 4.0}) {
      Scene s = base_scene(33, 25);
      s.objects.push_back(plane("wall", {0, 0, distance}, about_y(tilt), 0));
      Renderer renderer(s, 0);
      TransientImage im;
      renderer.render(0.0, im);
      const glm::dvec3 n = about_y(tilt) * glm::dvec3(0, 0, 1);
      for (auto [x, y] : {std::pair{16, 12}, {0, 0}, {32, 24}, {5, 20}, {27, 3}}) {
        const glm::dvec3 d = pixel_direction(s, x, y);
        const double t = glm::dot(glm::dvec3(0, 0, distance), n) / glm::dot(d, n);
        const double cos_i = std::abs(glm::dot(d, n));
        const double w = 2.5 * 0.7 / kPi * cos_i / (t * t);
        const std::size_t p = std::size_t(y) * 33 + x;
        const auto r = returns_of(im, p);
        ASSERT_EQ(r.size(), 1u) << "pixel " << x << "," << y;
        EXPECT_EQ(r[0].kind, ReturnKind::dirac);
        EXPECT_EQ(r[0].bounces, 0);
        EXPECT_NEAR(r[0].path_length_m, 2.0 * t, 1e-6 * 2.0 * t);
        EXPECT_NEAR(r[0].weight, w, 1e-6 * w);
        EXPECT_NEAR(im.first_range_m[p], t, 1e-6 * t);
        EXPECT_NEAR(im.direct[p], w, 1e-6 * w);
        EXPECT_EQ(im.indirect[p], 0.0f);
        EXPECT_EQ(r[0].path_rate_mps, 0.0f);
      }
      EXPECT_EQ(im.bin_count, 0u);  // nothing continuous in a direct-only scene
      EXPECT_EQ(renderer.statistics().mirror_returns, 0u);
      EXPECT_EQ(renderer.statistics().indirect_samples, 0u);
    }
  }
}

TEST(RendererDirect, SeparateLightUsesItsOwnDistanceCosineAndCone) {
  // A light off the camera: w = P ρ/π cos θ_l / d_l² with the light's distance and incidence,
  // L = d_l + d_camera; outside its beam cone nothing.
  Scene s = base_scene(33, 25);
  s.lights[0].colocated = false;
  s.lights[0].pose.position = {1.0, -0.5, 0.2};
  s.lights[0].pose.orientation = about_y(-0.2);  // beam axis tilted towards −x
  s.lights[0].beam_half_angle_deg = 20.0;
  s.objects.push_back(plane("wall", {0, 0, 3.0}, about_y(0.3), 0));
  Renderer renderer(s, 0);
  TransientImage im;
  renderer.render(0.0, im);
  const glm::dvec3 n = about_y(0.3) * glm::dvec3(0, 0, 1);
  const glm::dvec3 light = s.lights[0].pose.position;
  const glm::dvec3 axis = about_y(-0.2) * glm::dvec3(0, 0, 1);
  int lit = 0, dark = 0;
  for (std::uint32_t y = 0; y < 25; y += 3)
    for (std::uint32_t x = 0; x < 33; x += 2) {
      const glm::dvec3 d = pixel_direction(s, x, y);
      const double t = glm::dot(glm::dvec3(0, 0, 3.0), n) / glm::dot(d, n);
      const glm::dvec3 b = t * d;
      const glm::dvec3 to_light = light - b;
      const double dl = glm::length(to_light);
      const glm::dvec3 nb = glm::dot(n, d) < 0 ? n : -n;
      const double cos_i = glm::dot(nb, to_light) / dl;
      const bool in_beam = glm::dot(-to_light / dl, axis) >= std::cos(20.0 * kPi / 180.0);
      const auto r = returns_of(im, std::size_t(y) * 33 + x);
      if (!in_beam || cos_i <= 0) {
        EXPECT_TRUE(r.empty());
        ++dark;
        continue;
      }
      ++lit;
      ASSERT_EQ(r.size(), 1u);
      const double w = 2.5 * 0.7 / kPi * cos_i / (dl * dl);
      EXPECT_NEAR(r[0].weight, w, 1e-6 * w);
      EXPECT_NEAR(r[0].path_length_m, dl + t, 1e-6 * (dl + t));
    }
  EXPECT_GT(lit, 5);
  EXPECT_GT(dark, 5);
}

// ---- mirrors --------------------------------------------------------------------------------

struct MirrorWall {
  Scene scene = base_scene(33, 25);
  // Wall z = 3 (x, y ∈ [−0.9, 0.9]); mirror M1 in x = +1 facing −x, M2 in x = −1 facing +x,
  // both spanning z ∈ [0.3, 2.9], y ∈ [−1, 1]. Light and camera at the origin.
  MirrorWall() {
    MaterialSpec mirror;
    mirror.name = "mirror";
    mirror.kind = MaterialKind::mirror;
    mirror.reflectance = 0.8;
    scene.materials.push_back(mirror);
    scene.objects.push_back(rectangle("wall", {0, 0, 3}, glm::dquat(1, 0, 0, 0), 1.8, 1.8, 0));
    // Local +z → world −x: rotate −90° about y. Local x → world +z.
    scene.objects.push_back(rectangle("m1", {1, 0, 1.6}, about_y(-0.5 * kPi), 2.6, 2.0, 1));
    scene.objects.push_back(rectangle("m2", {-1, 0, 1.6}, about_y(0.5 * kPi), 2.6, 2.0, 1));
  }
};

/// Folded length light → X_1 → … → X_k → B for reflection points found by hand: intersect the
/// line from the receiver to the next image with each mirror plane x = ±1.
struct Folded {
  double length;
  double cos_b;
  double unfolded;
};
Folded folded_path(glm::dvec3 b, const std::vector<double>& mirror_x) {
  // Images of the origin light in x = m: x → 2m − x.
  std::vector<glm::dvec3> images{glm::dvec3(0)};
  for (double m : mirror_x) images.push_back({2 * m - images.back().x, 0, 0});
  glm::dvec3 receiver = b;
  double length = 0;
  glm::dvec3 first_point{};
  for (int k = int(mirror_x.size()) - 1; k >= 0; --k) {
    const glm::dvec3 img = images[k + 1];
    const double s = (mirror_x[k] - receiver.x) / (img.x - receiver.x);
    const glm::dvec3 x = receiver + s * (img - receiver);
    if (k == int(mirror_x.size()) - 1) first_point = x;
    length += glm::length(x - receiver);
    receiver = x;
  }
  length += glm::length(receiver);  // last reflection point → light at the origin
  const glm::dvec3 nb(0, 0, -1);
  return {length, glm::dot(nb, glm::normalize(first_point - b)), glm::length(b - images.back())};
}

TEST(RendererMirror, ImagePathLengthsAreExactForOneAndTwoMirrors) {
  MirrorWall mw;
  Renderer renderer(mw.scene, 0);
  TransientImage im;
  renderer.render(0.0, im);
  for (auto [x, y] : {std::pair{16, 12}, {12, 14}, {20, 9}}) {
    const std::size_t p = std::size_t(y) * 33 + x;
    const glm::dvec3 d = pixel_direction(mw.scene, x, y);
    const glm::dvec3 b = (3.0 / d.z) * d;
    const double camera = glm::length(b);
    auto r = returns_of(im, p);
    // Direct, M1, M2, M1→M2, M2→M1 (the symmetric wall sees all four mirror chains).
    ASSERT_EQ(r.size(), 5u) << x << "," << y;
    const std::vector<std::vector<double>> chains{{1.0}, {-1.0}, {1.0, -1.0}, {-1.0, 1.0}};
    for (const auto& chain : chains) {
      const Folded f = folded_path(b, chain);
      // The folded sum through the reflection points and the unfolded image distance agree.
      EXPECT_NEAR(f.length, f.unfolded, 1e-12);
      const double expected = f.length + camera;
      const double w = 2.5 * 0.7 / kPi * f.cos_b / (f.unfolded * f.unfolded) *
                       std::pow(0.8, double(chain.size()));
      bool found = false;
      for (const auto& ret : r) {
        if (ret.bounces != chain.size()) continue;
        // PathReturn stores float32: exact means the nearest float (or its neighbour) of the
        // double result, i.e. within 1e-9 m plus one float ulp (≈ 5e-7 m at 8 m).
        if (std::abs(double(ret.path_length_m) - expected) <= 1e-9 + float_ulp(expected)) {
          found = true;
          EXPECT_NEAR(ret.weight, w, 1e-6 * w);
        }
      }
      EXPECT_TRUE(found) << "chain of " << chain.size() << " starting at x=" << chain[0]
                         << " pixel " << x << "," << y << " expected L=" << expected;
    }
    EXPECT_NEAR(im.first_range_m[p], camera, 1e-6);
    double indirect = 0;
    for (const auto& ret : r)
      if (ret.bounces > 0) indirect += ret.weight;
    EXPECT_NEAR(im.indirect[p], indirect, 1e-6 * indirect);
  }
  EXPECT_GT(renderer.statistics().mirror_returns, 0u);
}

TEST(RendererMirror, GlossyMirrorSpreadsTheImageReturnIntoAnEmg) {
  // Small-slope glossy mirror (docs/sim-light-transport.md): with slopes α ~ N(0, σ²) per axis
  // the extra path is 2h(α∥² + cos²θ α⊥²), h = ab/(a+b) (a: image source → mirror point,
  // b: mirror point → receiver, unfolded), matched by an EMG of equal mean and variance:
  // decay τ = 2hσ²(1 + cos²θ), Gaussian σ_g = 2hσ²(1 − cos²θ); the weight stays the perfect
  // mirror's (the lobe integrates to it). Two glossy bounces add τ and σ_g².
  MirrorWall mw;
  const double roughness = 0.04;
  mw.scene.materials[1].roughness_rad = roughness;
  TransientImage im;
  Renderer(mw.scene, 0).render(0.0, im);
  MirrorWall perfect;
  TransientImage ref;
  Renderer(perfect.scene, 0).render(0.0, ref);
  const std::size_t p = 14 * 33 + 12;
  const auto r = returns_of(im, p), rr = returns_of(ref, p);
  ASSERT_EQ(r.size(), 5u);
  ASSERT_EQ(rr.size(), 5u);
  const glm::dvec3 d = pixel_direction(mw.scene, 12, 14);
  const glm::dvec3 b = (3.0 / d.z) * d;
  int single = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    EXPECT_EQ(r[k].path_length_m, rr[k].path_length_m);
    EXPECT_NEAR(r[k].weight, rr[k].weight, 1e-6 * rr[k].weight);
    if (r[k].bounces == 0) {
      EXPECT_EQ(r[k].kind, ReturnKind::dirac);
      continue;
    }
    EXPECT_EQ(r[k].kind, ReturnKind::emg);
    if (r[k].bounces != 1) continue;
    // Which mirror: the return's length tells (the pixel is off the centre column).
    const double camera = glm::length(b);
    const double mx =
        std::abs(folded_path(b, {1.0}).length + camera - r[k].path_length_m) < 1e-4 ? 1.0 : -1.0;
    const glm::dvec3 image(2 * mx, 0, 0);
    const double s = (mx - b.x) / (image.x - b.x);
    const glm::dvec3 x = b + s * (image - b);
    const double a = glm::length(x), unfolded = glm::length(b - image);
    const double h = a * (unfolded - a) / unfolded;
    const double c = std::abs(x.x) / a;  // |incoming · n|, n = ∓x
    const double s2 = roughness * roughness;
    EXPECT_NEAR(r[k].decay_m, 2 * h * s2 * (1 + c * c), 1e-6 * h * s2);
    EXPECT_NEAR(r[k].sigma_m, 2 * h * s2 * (1 - c * c), 1e-6 * h * s2);
    ++single;
  }
  EXPECT_EQ(single, 2);
}

TEST(RendererMirror, OccludedMirrorPathIsAbsent) {
  // A small blocker on the segment (M1 reflection point) → light of pixel (12, 12)'s M1 chain:
  // that return disappears, every other stays. (Off the centre column, so the M1 and M2 chains
  // have different lengths.)
  MirrorWall mw;
  const glm::dvec3 d = pixel_direction(mw.scene, 12, 12);
  const glm::dvec3 b = (3.0 / d.z) * d;
  ASSERT_NEAR(b.y, 0.0, 1e-12);
  const glm::dvec3 image(2, 0, 0);  // the light's image in x = 1
  const glm::dvec3 x1 = b + (1.0 - b.x) / (image.x - b.x) * (image - b);
  const glm::dvec3 axis = glm::normalize(x1);
  const glm::dquat facing = about_y(std::atan2(axis.x, axis.z));  // local +z along the segment
  mw.scene.objects.push_back(rectangle("blocker", 0.5 * x1, facing, 0.1, 0.1, 0));
  Renderer renderer(mw.scene, 0);
  TransientImage im;
  renderer.render(0.0, im);
  const auto r = returns_of(im, 12 * 33 + 12);
  ASSERT_EQ(r.size(), 4u);
  const double camera = glm::length(b);
  const double occluded = folded_path(b, {1.0}).length + camera;
  const double open = folded_path(b, {-1.0}).length + camera;
  ASSERT_GT(std::abs(occluded - open), 0.01);
  int single = 0;
  for (const auto& ret : r) {
    EXPECT_GT(std::abs(ret.path_length_m - occluded), 1e-3);
    if (ret.bounces == 1) {
      ++single;
      EXPECT_NEAR(ret.path_length_m, open, 1e-9 + float_ulp(open));
    }
  }
  EXPECT_EQ(single, 1);
}

TEST(RendererMirror, CameraLooksIntoAMirror) {
  // Mirror at 45° one metre ahead sends the centre ray to a wall at x = −2: first_range is the
  // mirror (1 m); returns: light → B → mirror → camera (L = √5 + 3, cos_B = 2/√5, d_l² = 5,
  // ×R) and light → mirror → B → mirror → camera (light image (1,0,1), L = 3 + 3, ×R²).
  Scene s = base_scene(33, 25);
  MaterialSpec mirror;
  mirror.name = "mirror";
  mirror.kind = MaterialKind::mirror;
  mirror.reflectance = 0.9;
  s.materials.push_back(mirror);
  s.objects.push_back(rectangle("m", {0, 0, 1}, about_y(-0.75 * kPi), 0.5, 0.5, 1));
  s.objects.push_back(rectangle("wall", {-2, 0, 1}, about_y(0.5 * kPi), 2.0, 2.0, 0));
  Renderer renderer(s, 0);
  TransientImage im;
  renderer.render(0.0, im);
  const std::size_t p = 12 * 33 + 16;
  EXPECT_NEAR(im.first_range_m[p], 1.0, 1e-6);
  const auto r = returns_of(im, p);
  ASSERT_EQ(r.size(), 2u);
  const double w1 = 2.5 * 0.7 / kPi * (2.0 / std::sqrt(5.0)) / 5.0 * 0.9;
  const double w2 = 2.5 * 0.7 / kPi * 1.0 / 9.0 * 0.81;
  const PathReturn& a = r[0].bounces == 1 ? r[0] : r[1];
  const PathReturn& b = r[0].bounces == 1 ? r[1] : r[0];
  EXPECT_EQ(a.bounces, 1);
  EXPECT_EQ(b.bounces, 2);
  EXPECT_NEAR(a.path_length_m, std::sqrt(5.0) + 3.0, 1e-9 + float_ulp(std::sqrt(5.0) + 3.0));
  EXPECT_NEAR(b.path_length_m, 6.0, 1e-9 + float_ulp(6.0));
  EXPECT_NEAR(a.weight, w1, 1e-6 * w1);
  EXPECT_NEAR(b.weight, w2, 1e-6 * w2);
  EXPECT_EQ(im.direct[p], 0.0f);  // everything this pixel sees came via the mirror
  EXPECT_NEAR(im.indirect[p], w1 + w2, 1e-6 * (w1 + w2));
}

TEST(RendererMirror, SphereMirrorIsRejectedWithItsName) {
  Scene s = base_scene(8, 6);
  MaterialSpec mirror;
  mirror.name = "chrome";
  mirror.kind = MaterialKind::mirror;
  s.materials.push_back(mirror);
  ObjectSpec ball;
  ball.name = "ball";
  ball.shape = ShapeKind::sphere;
  ball.material = 1;
  s.objects.push_back(ball);
  try {
    Renderer renderer(s, 0);
    FAIL() << "a spherical mirror must be rejected";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ball"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("chrome"), std::string::npos) << e.what();
  }
}

TEST(RendererValidation, BadSceneValuesNameTheFieldAndValue) {
  const auto message = [](const Scene& s) {
    try {
      Renderer renderer(s, 0);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Scene s = base_scene(8, 6);
  s.objects.push_back(plane("wall", {0, 0, 2}, glm::dquat(0, 0, 0, 0), 0));
  EXPECT_NE(message(s).find("objects[0] ('wall').pose.orientation"), std::string::npos)
      << message(s);
  s.objects[0].pose.orientation = glm::dquat(1, 0, 0, 0);
  s.objects[0].material = 3;
  EXPECT_NE(message(s).find("material = 3"), std::string::npos) << message(s);
  s.objects[0].material = 0;
  s.materials[0].albedo = 1.5;
  EXPECT_NE(message(s).find("albedo = 1.5"), std::string::npos) << message(s);
  s.materials[0].albedo = 0.5;
  s.render.bin_width_m = 0;
  EXPECT_NE(message(s).find("render.bin_width_m = 0"), std::string::npos) << message(s);
  s.render.bin_width_m = 0.02;
  s.lights[0].beam_half_angle_deg = 0;
  EXPECT_NE(message(s).find("lights[0] ('emitter').beam_half_angle_deg = 0"), std::string::npos)
      << message(s);
  s.lights[0].beam_half_angle_deg = 90;
  EXPECT_EQ(message(s), "no error");
  EXPECT_THROW(Renderer(s, 1), std::invalid_argument);  // no camera 1
}

// ---- interreflection ------------------------------------------------------------------------

struct CornerReference {
  double weight = 0;       // ρ_B/π · E_B [a.u.]
  double mean_length = 0;  // weight-averaged path length [m]
};

/// Midpoint quadrature over the rectangle A (centre c, unit axes u, v, half sizes, normal n) of
/// the one-bounce weight at B (normal nb, camera distance s), light P at the origin.
CornerReference corner_quadrature(glm::dvec3 b, glm::dvec3 nb, double s, double albedo_b,
                                  glm::dvec3 c, glm::dvec3 u, glm::dvec3 v, double hu, double hv,
                                  glm::dvec3 n, double albedo_a, double power, int grid) {
  CornerReference ref;
  double sum = 0, sum_l = 0;
  const double da = (2 * hu / grid) * (2 * hv / grid);
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j) {
      const glm::dvec3 a =
          c + (-hu + (i + 0.5) * 2 * hu / grid) * u + (-hv + (j + 0.5) * 2 * hv / grid) * v;
      const glm::dvec3 to_light = -a;
      const double dl = glm::length(to_light);
      const double cos_i = glm::dot(n, to_light) / dl;
      const glm::dvec3 ab = b - a;
      const double r = glm::length(ab);
      const double cos_a = glm::dot(n, ab) / r, cos_b = glm::dot(nb, -ab) / r;
      if (cos_i <= 0 || cos_a <= 0 || cos_b <= 0) continue;
      const double radiance_a = power * albedo_a / kPi * cos_i / (dl * dl);
      const double dw = albedo_b / kPi * radiance_a * cos_a * cos_b / (r * r) * da;
      sum += dw;
      sum_l += dw * (dl + r + s);
    }
  ref.weight = sum;
  ref.mean_length = sum_l / sum;
  return ref;
}

TEST(RendererInterreflection, CornerMatchesReferenceIntegral) {
  // Left wall x = −1 (z ∈ [2, 4], normal +x), back wall z = 4 (x ∈ [−1, 1], normal −z), both
  // y ∈ [−1, 1]: a diffuse corner lit by the camera's light.
  Scene s = base_scene(16, 12);
  s.materials[0].albedo = 0.6;
  MaterialSpec back;
  back.name = "back";
  back.albedo = 0.8;
  s.materials.push_back(back);
  s.objects.push_back(rectangle("left", {-1, 0, 3}, about_y(0.5 * kPi), 2.0, 2.0, 0));
  s.objects.push_back(rectangle("back", {0, 0, 4}, about_y(kPi), 2.0, 2.0, 1));
  s.render.max_bounces = 1;
  s.render.indirect_noise_target = 0.004;
  s.render.max_samples = 1u << 18;
  s.render.bin_width_m = 0.01;
  Renderer renderer(s, 0);
  TransientImage im;
  renderer.render(0.0, im);
  ASSERT_GT(im.bin_count, 0u);
  ASSERT_EQ(im.bin_lights.size(), 1u);

  int checked_left = 0, checked_back = 0;
  for (auto [x, y] : {std::pair{2, 5}, {3, 8}, {8, 6}, {10, 3}, {9, 7}}) {
    const glm::dvec3 d = pixel_direction(s, x, y);
    const double t_left = -1.0 / d.x;  // x = −1
    const glm::dvec3 on_left = t_left * d;
    CornerReference ref;
    double s_cam;
    bool on_left_wall = d.x < 0 && on_left.z >= 2 && on_left.z <= 4 && std::abs(on_left.y) <= 1;
    if (on_left_wall) {
      s_cam = t_left;
      ref = corner_quadrature(on_left, {1, 0, 0}, s_cam, 0.6, {0, 0, 4}, {1, 0, 0}, {0, 1, 0}, 1, 1,
                              {0, 0, -1}, 0.8, 2.5, 600);
      ++checked_left;
    } else {
      s_cam = 4.0 / d.z;
      const glm::dvec3 b = s_cam * d;
      ASSERT_LE(std::abs(b.x), 1.0);
      ASSERT_LE(std::abs(b.y), 1.0);
      ref = corner_quadrature(b, {0, 0, -1}, s_cam, 0.8, {-1, 0, 3}, {0, 0, 1}, {0, 1, 0}, 1, 1,
                              {1, 0, 0}, 0.6, 2.5, 600);
      ++checked_back;
    }
    const std::size_t p = std::size_t(y) * 16 + x;
    // The renderer stops when the standard error ≤ target × estimate: 3 standard errors, plus
    // the quadrature's own error (midpoint rule, ~1e-4 here).
    EXPECT_NEAR(im.indirect[p], ref.weight, 3 * 0.004 * ref.weight + 2e-4 * ref.weight)
        << "pixel " << x << "," << y;
    // The binned path-length distribution: its weighted mean of bin centres.
    double sum = 0, sum_l = 0;
    const float* bins = im.bins.data() + p * im.bin_count;
    for (std::uint32_t k = 0; k < im.bin_count; ++k) {
      sum += bins[k];
      sum_l += bins[k] * (im.bin_start_m + (k + 0.5) * im.bin_width_m);
    }
    EXPECT_NEAR(sum, im.indirect[p], 1e-5 * sum);
    EXPECT_NEAR(sum_l / sum, ref.mean_length, 0.5 * im.bin_width_m);
    // Indirect light arrives after the direct return (triangle inequality).
    const auto r = returns_of(im, p);
    ASSERT_EQ(r.size(), 1u);
    EXPECT_LT(r[0].path_length_m, sum_l / sum);
  }
  EXPECT_GE(checked_left, 2);
  EXPECT_GE(checked_back, 2);
  EXPECT_GT(renderer.statistics().indirect_samples, 0u);
}

TEST(RendererInterreflection, IntegratingSphereGivesTheAnalyticBounces) {
  // Inside a diffuse sphere of radius R, cos θ_A cos θ_B / r² = 1/(4R²) for any two points, so the
  // n-th bounce irradiance is uniform: E_1 = ρ/(4πR²) · Φ with Φ = 4πP (isotropic light anywhere
  // inside), E_{n+1} = ρ E_n (integrating-sphere theory, e.g. Goebel 1967). Pixel weights:
  // one bounce ρ²P/(πR²), two bounces + ρ³P/(πR²) — at every pixel, whatever the light's offset.
  const double radius = 2.0, albedo = 0.6, power = 2.5;
  Scene s = base_scene(16, 12);
  s.materials[0].albedo = albedo;
  s.lights[0].colocated = false;
  s.lights[0].pose.position = {0.5, 0.3, -0.4};
  s.lights[0].beam_half_angle_deg = 180.0;  // isotropic
  ObjectSpec ball;
  ball.name = "integrating_sphere";
  ball.shape = ShapeKind::sphere;
  ball.radius = radius;
  ball.material = 0;
  s.objects.push_back(ball);
  s.render.indirect_noise_target = 0.004;
  s.render.max_samples = 1u << 18;
  const double one = albedo * albedo * power / (kPi * radius * radius);
  for (std::uint32_t bounces : {1u, 2u}) {
    s.render.max_bounces = bounces;
    Renderer renderer(s, 0);
    TransientImage im;
    renderer.render(0.0, im);
    const double expected = bounces == 1 ? one : one * (1 + albedo);
    double worst = 0, mean_error = 0, rms = 0;
    for (std::size_t p = 0; p < im.pixel_count(); ++p) {
      EXPECT_NEAR(im.first_range_m[p], radius, 1e-5);
      worst = std::max(worst, std::abs(im.indirect[p] - expected) / expected);
      mean_error += (im.indirect[p] - expected) / expected / double(im.pixel_count());
      rms += std::pow((im.indirect[p] - expected) / expected, 2) / double(im.pixel_count());
    }

    // Unbiased: the mean over 192 pixels within 3 standard errors of 0 (measured 4e-4 for both);
    // the noise target honoured: RMS ≈ target (measured 0.0039 and 0.0042); no pixel beyond 5×.
    EXPECT_LT(std::abs(mean_error), 3 * 0.004 / std::sqrt(double(im.pixel_count())))
        << bounces << " bounce(s)";
    EXPECT_LT(std::sqrt(rms), 1.5 * 0.004) << bounces << " bounce(s)";
    EXPECT_LT(worst, 5 * 0.004) << bounces << " bounce(s)";
  }
}

TEST(RendererInterreflection, SkippedWhenNothingCanCreateIt) {
  // Albedo 0 on the second wall and max_bounces 0: no samples, no bins.
  Scene s = base_scene(16, 12);
  s.objects.push_back(rectangle("left", {-1, 0, 3}, about_y(0.5 * kPi), 2.0, 2.0, 0));
  s.objects.push_back(rectangle("back", {0, 0, 4}, about_y(kPi), 2.0, 2.0, 0));
  s.render.max_bounces = 0;
  Renderer renderer(s, 0);
  TransientImage im;
  renderer.render(0.0, im);
  EXPECT_EQ(renderer.statistics().indirect_samples, 0u);
  EXPECT_EQ(im.bin_count, 0u);
  s.render.max_bounces = 1;
  s.materials[0].albedo = 0.0;
  Renderer black(s, 0);
  black.render(0.0, im);
  EXPECT_EQ(black.statistics().indirect_samples, 0u);
}

// ---- determinism ----------------------------------------------------------------------------

Scene small_corner() {
  Scene s = base_scene(24, 16);
  s.objects.push_back(rectangle("left", {-1, 0, 3}, about_y(0.5 * kPi), 2.0, 2.0, 0));
  s.objects.push_back(rectangle("back", {0, 0, 4}, about_y(kPi), 2.0, 2.0, 0));
  s.render.max_bounces = 1;
  s.render.indirect_noise_target = 0.05;
  s.render.max_samples = 1u << 14;  // high enough that every pixel meets the target
  return s;
}

bool same_returns(const std::vector<PathReturn>& a, const std::vector<PathReturn>& b) {
  // Field by field: the struct's padding byte is not part of the value.
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const PathReturn &x = a[i], &y = b[i];
    if (std::memcmp(&x.path_length_m, &y.path_length_m, 4) ||
        std::memcmp(&x.weight, &y.weight, 4) ||
        std::memcmp(&x.path_rate_mps, &y.path_rate_mps, 4) ||
        std::memcmp(&x.sigma_m, &y.sigma_m, 4) || std::memcmp(&x.decay_m, &y.decay_m, 4) ||
        x.light != y.light || x.kind != y.kind || x.bounces != y.bounces)
      return false;
  }
  return true;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(RendererDeterminism, SameSeedIsBitIdenticalForAnyThreadCount) {
  const Scene s = small_corner();
  TransientImage a, b;
  Renderer one(s, 0), many(s, 0);
  one.set_thread_count(1);
  many.set_thread_count(5);
  std::uint64_t progress_calls = 0, last_done = 0, last_total = 0;
  one.render(0.0, a, [&](std::uint64_t done, std::uint64_t total) {
    ++progress_calls;
    EXPECT_GE(done, last_done);
    last_done = done;
    last_total = total;
  });
  many.render(0.0, b);
  EXPECT_GT(progress_calls, 0u);
  EXPECT_EQ(last_done, last_total);
  EXPECT_EQ(a.bin_count, b.bin_count);
  EXPECT_EQ(a.bin_start_m, b.bin_start_m);
  EXPECT_TRUE(same_bits(a.bins, b.bins));
  EXPECT_TRUE(same_bits(a.indirect, b.indirect));
  EXPECT_TRUE(same_bits(a.direct, b.direct));
  EXPECT_TRUE(same_bits(a.return_begin, b.return_begin));
  EXPECT_TRUE(same_returns(a.returns, b.returns));
}

TEST(RendererDeterminism, DifferentSeedChangesOnlyTheIndirectPart) {
  Scene s = small_corner();
  TransientImage a, b;
  Renderer(s, 0).render(0.0, a);
  s.render.seed = 7;
  Renderer(s, 0).render(0.0, b);
  EXPECT_TRUE(same_returns(a.returns, b.returns));
  EXPECT_TRUE(same_bits(a.direct, b.direct));
  EXPECT_TRUE(same_bits(a.first_range_m, b.first_range_m));
  EXPECT_FALSE(same_bits(a.indirect, b.indirect));
  // …and only within the estimate's noise: the renderer stops at standard error ≤ target ×
  // estimate, so two independent renders differ by √2·target relative RMS (seed-independent
  // estimates; measured 1.0× on this corner, 0.98–1.02× over 30 seeds), never by 6√2·target.
  double sum2 = 0;
  int n = 0;
  for (std::size_t p = 0; p < a.pixel_count(); ++p) {
    if (!(a.indirect[p] > 0)) continue;
    const double rel = (double(b.indirect[p]) - a.indirect[p]) / a.indirect[p];
    EXPECT_LT(std::abs(rel), 6 * std::sqrt(2.0) * 0.05) << "pixel " << p;
    sum2 += rel * rel;
    ++n;
  }
  ASSERT_GT(n, 100);
  const double rms_over_expected = std::sqrt(sum2 / n) / (std::sqrt(2.0) * 0.05);
  EXPECT_GT(rms_over_expected, 0.5);
  EXPECT_LT(rms_over_expected, 1.5);
}

// ---- subsurface -----------------------------------------------------------------------------

TEST(RendererSubsurface, EmgCharacteristicIsAnalyticAndMatchesTheDensity) {
  // transient.hpp: H(ν) = w e^{iκL} e^{−κ²σ²/2}/(1 − iκτ), κ = 2πν/c; and the same from the EMG
  // density f(x) = (λ/2) e^{(λ/2)(2μ + λσ² − 2x)} erfc((μ + λσ² − x)/(√2σ)), λ = 1/τ.
  Scene s = base_scene(33, 25);
  s.materials[0].subsurface = SubsurfaceSpec{0.04, 0.12};
  s.objects.push_back(plane("skin", {0, 0, 2.0}, glm::dquat(1, 0, 0, 0), 0));
  Renderer renderer(s, 0);
  TransientImage im;
  renderer.render(0.0, im);
  const std::size_t p = 12 * 33 + 16;
  const auto r = returns_of(im, p);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].kind, ReturnKind::emg);
  EXPECT_FLOAT_EQ(r[0].sigma_m, 0.04f);
  EXPECT_FLOAT_EQ(r[0].decay_m, 0.12f);
  const double w = 2.5 * 0.7 / kPi / 4.0;
  EXPECT_NEAR(r[0].weight, w, 1e-6 * w);
  EXPECT_NEAR(im.direct[p], w, 1e-6 * w);
  const double mu = r[0].path_length_m, sigma = r[0].sigma_m, tau = r[0].decay_m;
  const double lambda = 1.0 / tau;
  for (double f : {23e6, 60e6, 180e6}) {
    const double kappa = 2 * kPi * f / core::kSpeedOfLight;
    const std::complex<double> analytic = std::polar(double(r[0].weight), kappa * mu) *
                                          std::exp(-0.5 * kappa * kappa * sigma * sigma) /
                                          std::complex<double>(1.0, -kappa * tau);
    const std::complex<double> rendered = characteristic(im, p, 0, f);
    EXPECT_NEAR(std::abs(rendered - analytic), 0.0, 1e-12 * w);
    // Trapezoid over the density, [μ − 12σ, μ + 40τ], step σ/200.
    std::complex<double> numeric = 0;
    const double lo = mu - 12 * sigma, hi = mu + 40 * tau, h = sigma / 200;
    for (double x = lo; x <= hi; x += h) {
      const double density =
          0.5 * lambda * std::exp(0.5 * lambda * (2 * mu + lambda * sigma * sigma - 2 * x)) *
          std::erfc((mu + lambda * sigma * sigma - x) / (std::sqrt(2.0) * sigma));
      numeric += density * std::polar(1.0, kappa * x) * h;
    }
    numeric *= double(r[0].weight);
    EXPECT_NEAR(std::abs(rendered - numeric), 0.0, 1e-6 * w) << f;
  }
}

// ---- motion ---------------------------------------------------------------------------------

TEST(RendererMotion, PathRateEqualsFiniteDifferenceOfPathLengths) {
  // A translating sphere, a rotating tilted plate (fan-like, about a pivot) and a moving, turning
  // camera with its colocated light, plus a static separate light: dL/dt of every return equals the
  // central difference (L(t+δ) − L(t−δ))/2δ, radial velocity = −d(first_range)/dt.
  Scene s = base_scene(33, 25);
  s.cameras[0].motion.velocity_mps = {0.05, 0.0, 0.4};
  s.cameras[0].motion.angular_velocity_radps = {0.0, 0.15, 0.05};  // panning and rolling
  LightSpec side;
  side.name = "side";
  side.device = 0;
  side.colocated = false;
  side.pose.position = {0.8, -0.3, 0.0};
  side.power = 1.5;
  s.lights.push_back(side);
  ObjectSpec ball;
  ball.name = "ball";
  ball.shape = ShapeKind::sphere;
  ball.radius = 0.6;
  ball.pose.position = {-0.5, 0.1, 3.0};
  ball.motion.velocity_mps = {1.0, -0.5, -3.0};
  s.objects.push_back(ball);
  ObjectSpec fan = rectangle("fan", {0.9, 0.0, 4.0}, about_y(0.4), 1.5, 1.5, 0);
  fan.motion.angular_velocity_radps = {0.0, 0.0, 2.0};
  fan.motion.pivot = {0.9, 0.3, 4.0};
  fan.motion.velocity_mps = {0.0, 0.2, 0.0};
  s.objects.push_back(fan);
  s.objects.push_back(plane("back", {0, 0, 8.0}, glm::dquat(1, 0, 0, 0), 0));
  const double t = 0.2, dt = 1e-3;
  Renderer renderer(s, 0);
  TransientImage now, before, after;
  renderer.render(t, now);
  renderer.render(t - dt, before);
  renderer.render(t + dt, after);
  int checked = 0, checked_range = 0;
  for (std::size_t p = 0; p < now.pixel_count(); p += 7) {
    const auto r0 = returns_of(now, p), rm = returns_of(before, p), rp = returns_of(after, p);
    if (r0.size() != rm.size() || r0.size() != rp.size() || r0.empty()) continue;
    if (std::abs(after.first_range_m[p] - before.first_range_m[p]) > 0.1) continue;  // an edge
    for (std::size_t k = 0; k < r0.size(); ++k) {
      if (r0[k].light != rp[k].light || r0[k].light != rm[k].light) continue;
      // Only where L(t) is locally linear (not at a silhouette, where the hit point races).
      const double curvature = double(rp[k].path_length_m) - 2.0 * double(r0[k].path_length_m) +
                               double(rm[k].path_length_m);
      if (std::abs(curvature) > 2e-5) continue;
      const double fd = (double(rp[k].path_length_m) - double(rm[k].path_length_m)) / (2 * dt);
      // float path lengths (≈ 5e-7 m) over 2 ms: ±3e-4 m/s; curvature of L(t): ~1e-4 m/s.
      EXPECT_NEAR(r0[k].path_rate_mps, fd, 2e-3 + 1e-3 * std::abs(fd)) << "pixel " << p;
      ++checked;
    }
    const double range_curvature = double(after.first_range_m[p]) -
                                   2.0 * double(now.first_range_m[p]) +
                                   double(before.first_range_m[p]);
    if (std::abs(range_curvature) > 1e-5) continue;  // a silhouette: not locally linear
    const double range_fd =
        (double(after.first_range_m[p]) - double(before.first_range_m[p])) / (2 * dt);
    EXPECT_NEAR(now.radial_velocity_mps[p], -range_fd, 2e-3 + 1e-3 * std::abs(range_fd));
    ++checked_range;
  }
  EXPECT_GT(checked_range, 50);
  EXPECT_GT(checked, 100);
}

// ---- fog ------------------------------------------------------------------------------------

TEST(RendererFog, AttenuationAndSingleScatteringBeforeTheSurface) {
  // Beer–Lambert: the direct return carries e^{−σ_t L}; single scattering adds
  // W_fog = ∫_{t0}^{D'} σ_s p_HG(cos π) P/t² e^{−2σ_t t} dt (light at the camera, d_l = t,
  // backscatter), all at path lengths below the surface's.
  Scene s = base_scene(33, 25);
  s.objects.push_back(plane("wall", {0, 0, 3.0}, glm::dquat(1, 0, 0, 0), 0));
  TransientImage clear, foggy;
  Renderer(s, 0).render(0.0, clear);
  const double sigma_s = 0.05, sigma_a = 0.02, g = 0.3;
  s.medium = MediumSpec{sigma_s, sigma_a, g};
  Renderer renderer(s, 0);
  renderer.render(0.0, foggy);
  EXPECT_GT(renderer.statistics().medium_samples, 0u);
  ASSERT_GT(foggy.bin_count, 0u);
  for (std::size_t p :
       {std::size_t(12 * 33 + 16), std::size_t(3 * 33 + 30), std::size_t(20 * 33 + 2)}) {
    const auto rc = returns_of(clear, p), rf = returns_of(foggy, p);
    ASSERT_EQ(rc.size(), 1u);
    ASSERT_EQ(rf.size(), 1u);
    const double length = rc[0].path_length_m;
    EXPECT_NEAR(rf[0].weight, rc[0].weight * std::exp(-(sigma_s + sigma_a) * length),
                1e-6 * rc[0].weight);
    // Reference integral by the midpoint rule (10⁵ steps) over [t0, camera distance].
    const double end = foggy.first_range_m[p];
    const double hg = (1 - g * g) / (4 * kPi * std::pow(1 + g * g + 2 * g, 1.5));
    double ref = 0;
    const int n = 100000;
    const double h = (end - kFogNearClipM) / n;
    for (int i = 0; i < n; ++i) {
      const double tt = kFogNearClipM + (i + 0.5) * h;
      ref += sigma_s * hg * 2.5 / (tt * tt) * std::exp(-2 * (sigma_s + sigma_a) * tt) * h;
    }
    double sum = 0, last_bin_end = 0;
    const float* bins = foggy.bins.data() + p * foggy.bin_count;
    for (std::uint32_t k = 0; k < foggy.bin_count; ++k) {
      sum += bins[k];
      if (bins[k] > 0) last_bin_end = foggy.bin_start_m + (k + 1) * foggy.bin_width_m;
    }
    EXPECT_NEAR(sum, ref, 2e-3 * ref);
    EXPECT_NEAR(foggy.indirect[p], ref, 2e-3 * ref);
    EXPECT_LE(last_bin_end, length + foggy.bin_width_m);  // fog returns come before the wall
    EXPECT_GE(foggy.bin_start_m, 2 * kFogNearClipM - foggy.bin_width_m);
  }
}

// ---- synthetic returns ----------------------------------------------------------------------

TEST(RendererSynthetic, EveryPixelGetsTheListedReturnsAndGroundTruth) {
  Scene s = base_scene(4, 3);
  s.synthetic_returns = {{5.0, 0.3, 0.0, 0.0}, {3.0, 1.0, 0.02, 0.05}, {7.5, 0.1, 0.0, 0.0}};
  Renderer renderer(s, 0);
  TransientImage im;
  renderer.render(0.0, im);
  for (std::size_t p = 0; p < im.pixel_count(); ++p) {
    const auto r = returns_of(im, p);
    ASSERT_EQ(r.size(), 3u);
    EXPECT_EQ(r[1].kind, ReturnKind::emg);
    EXPECT_EQ(r[0].kind, ReturnKind::dirac);
    EXPECT_FLOAT_EQ(im.first_range_m[p], 1.5f);  // shortest path 3 m / 2
    EXPECT_FLOAT_EQ(im.direct[p], 1.0f);
    EXPECT_FLOAT_EQ(im.indirect[p], 0.4f);
  }
}

}  // namespace
}  // namespace tofpipe::sim
