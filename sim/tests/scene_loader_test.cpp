// Scene files (scene_loader.hpp, docs/sim-scenes.md): every reference scene in sim/scenes loads
// and validates and matches the hand computations in its header comment (mirror wall path
// lengths by the image method, seed 000 Figs. 1/6; corner beam geometry, Fig. 10; SNR 70:1 of
// Fig. 11b); poses from look_at / normal give the REP-103 optical frame; every bad input gives
// "<file>: <field path>: <problem> (value: <value>)"; mutated files never crash the loader.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/scene_lookup.hpp"
#include "tofpipe/sim/simulator.hpp"

namespace tofpipe::sim {
namespace {

namespace fs = std::filesystem;

const fs::path kScenes = fs::path(TOFPIPE_SOURCE_DIR) / "sim" / "scenes";

std::string read_text(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::vector<fs::path> reference_scenes() {
  std::vector<fs::path> scenes;
  for (const auto& entry : fs::directory_iterator(kScenes))
    if (entry.path().extension() == ".yaml") scenes.push_back(entry.path());
  std::sort(scenes.begin(), scenes.end());
  return scenes;
}

void expect_near(const glm::dvec3& actual, const glm::dvec3& expected, double tolerance,
                 const std::string& what) {
  EXPECT_NEAR(actual.x, expected.x, tolerance) << what;
  EXPECT_NEAR(actual.y, expected.y, tolerance) << what;
  EXPECT_NEAR(actual.z, expected.z, tolerance) << what;
}

const ObjectSpec& object_named(const Scene& scene, const std::string& name) {
  for (const auto& object : scene.objects)
    if (object.name == name) return object;
  throw std::runtime_error("no object " + name);
}

// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, EveryReferenceSceneLoadsAndValidates) {
  const std::vector<std::string> required = {
      "mirror_wall",   "corner",      "corner_range", "fig11a_sparse",
      "fig11b_emg",    "projectile",  "fan",          "shared_room_2",
      "shared_room_4", "calibration", "fog",          "transient_cube_example"};
  std::vector<std::string> found;
  for (const auto& path : reference_scenes()) {
    SCOPED_TRACE(path.string());
    Scene scene;
    ASSERT_NO_THROW(scene = load_scene(path.string()));
    EXPECT_EQ(scene.source_path, path.string());
    EXPECT_EQ(scene.name, path.stem().string()) << "name: should match the file name";
    EXPECT_FALSE(scene.description.empty());
    EXPECT_NO_THROW(validate_scene(scene));
    // Each file starts with a header comment citing its source.
    const std::string text = read_text(path);
    EXPECT_EQ(text.rfind("# ", 0), 0u);
    EXPECT_TRUE(text.find("seed 00") != std::string::npos ||
                text.find("issue 4") != std::string::npos);
    found.push_back(path.stem().string());
  }
  for (const auto& name : required)
    EXPECT_NE(std::find(found.begin(), found.end(), name), found.end()) << name << ".yaml missing";
}

TEST(SceneLoader, LookAtGivesTheOpticalFrame) {
  // REP-103 optical frame: z forward, x right, y down. A camera at the origin looking at +x with
  // up +z: optical z → +x, optical x (right) → −y, optical y (down) → −z.
  const Scene scene = parse_scene(R"(
cameras:
  - name: cam
    pose: {position: [0, 0, 0], look_at: [5, 0, 0], up: [0, 0, 1]}
    capture: {base_frequency_hz: 20e6}
lights: [{name: l, device: cam}]
synthetic_returns: [{path_length_m: 1}]
)",
                                  "look_at.yaml");
  const glm::dquat q = scene.cameras[0].pose.orientation;
  expect_near(q * glm::dvec3(0, 0, 1), {1, 0, 0}, 1e-12, "optical z");
  expect_near(q * glm::dvec3(1, 0, 0), {0, -1, 0}, 1e-12, "optical x");
  expect_near(q * glm::dvec3(0, 1, 0), {0, 0, -1}, 1e-12, "optical y");
  EXPECT_NEAR(glm::length(q), 1.0, 1e-12);

  // Looking down the −y axis from (1, 2, 3) with up +z: right is −x, down is −z.
  const Scene other = parse_scene(R"(
cameras:
  - name: cam
    pose: {position: [1, 2, 3], look_at: [1, -4, 3]}
    capture: {base_frequency_hz: 20e6}
lights: [{name: l, device: cam}]
synthetic_returns: [{path_length_m: 1}]
)",
                                  "look_at2.yaml");
  const Pose& pose = other.cameras[0].pose;
  expect_near(pose.position, {1, 2, 3}, 0, "position");
  expect_near(pose.orientation * glm::dvec3(0, 0, 1), {0, -1, 0}, 1e-12, "z");
  expect_near(pose.orientation * glm::dvec3(1, 0, 0), {-1, 0, 0}, 1e-12, "x");
  expect_near(pose.orientation * glm::dvec3(0, 1, 0), {0, 0, -1}, 1e-12, "y");
}

TEST(SceneLoader, NormalQuaternionAndLightPoses) {
  const Scene scene = parse_scene(R"(
cameras: [{name: cam, capture: {base_frequency_hz: 20e6}}]
lights:
  - {name: spot, device: cam, colocated: false, pose: {position: [1, 1, 0], look_at: [1, 1, 5]}}
materials: [{name: m}]
objects:
  - {shape: rectangle, material: m, size: [2, 1], pose: {position: [3, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}}
  - {shape: plane, material: m, pose: {position: [0, 0, -1], normal: [0, 0, 2]}}
  - {shape: box, material: m, size: [1, 2, 3], pose: {orientation_xyzw: [0, 0, 0.7072, 0.7072]}}
)",
                                  "poses.yaml");
  // Rectangle: local z = the normal, local y = up (projected), local x = y × z.
  const glm::dquat r = scene.objects[0].pose.orientation;
  expect_near(r * glm::dvec3(0, 0, 1), {-1, 0, 0}, 1e-12, "rectangle normal");
  expect_near(r * glm::dvec3(0, 1, 0), {0, 0, 1}, 1e-12, "rectangle up");
  expect_near(r * glm::dvec3(1, 0, 0), {0, -1, 0}, 1e-12, "rectangle x");
  EXPECT_EQ(scene.objects[0].size.x, 2.0);
  EXPECT_EQ(scene.objects[0].size.y, 1.0);
  // A normal along z takes the fallback up +y; the normal is normalised.
  const glm::dquat p = scene.objects[1].pose.orientation;
  expect_near(p * glm::dvec3(0, 0, 1), {0, 0, 1}, 1e-12, "plane normal");
  expect_near(p * glm::dvec3(0, 1, 0), {0, 1, 0}, 1e-12, "plane fallback up");
  // A quaternion with rounded digits (norm 1.00015) is normalised: 90° about z.
  const glm::dquat b = scene.objects[2].pose.orientation;
  EXPECT_NEAR(glm::length(b), 1.0, 1e-12);
  expect_near(b * glm::dvec3(1, 0, 0), {0, 1, 0}, 1e-12, "box x after 90° about z");
  // A placed light: local z = beam axis towards look_at.
  EXPECT_FALSE(scene.lights[0].colocated);
  expect_near(scene.lights[0].pose.orientation * glm::dvec3(0, 0, 1), {0, 0, 1}, 1e-12, "beam");
  // Defaults of scene.hpp where nothing is given.
  const CameraSpec& cam = scene.cameras[0];
  EXPECT_EQ(cam.width, 320u);
  EXPECT_EQ(cam.height, 240u);
  EXPECT_EQ(cam.capture.base_frequency_hz, 20e6);
  EXPECT_EQ(cam.capture.order, 3u);  // 3 × 23 MHz = 69 MHz ≤ light_max_hz 80 MHz (OPT8241)
  EXPECT_EQ(cam.capture.phase_scheme, PhaseScheme::arccos);
  EXPECT_EQ(cam.sensor.fpn_seed, 0u);
  EXPECT_EQ(cam.sensor.full_well_electrons, 20000.0);
  EXPECT_EQ(scene.render.max_bounces, 1u);
  EXPECT_EQ(scene.lights[0].device, 0);
}

TEST(SceneLoader, EveryFieldIsSettable) {
  const std::string base = kScenes.string();
  const Scene s = parse_scene(R"(
name: all
description: every key
duration_s: 0.5
cameras:
  - name: a
    sensor_id: 2
    width: 64
    height: 48
    intrinsics: {fx: 50, fy: 51, cx: 31.5, cy: 23.5, fov_deg: 60}
    pose: {position: [0, 0, 1], orientation_xyzw: [0, 0, 0, 1]}
    motion: {velocity_mps: [1, 0, 0], angular_velocity_radps: [0, 0, 0.1], pivot: [0, 0, 1]}
    limits: {light_min_hz: 10e6, light_max_hz: 70e6, sensor_max_hz: 90e6}
    sensor:
      light_waveform: {shape: triangle, harmonics: 9, duty_cycle: 0.5}
      sensor_waveform: {shape: square, harmonics: 7, duty_cycle: 0.4}
      electrons_per_unit_per_s: 3e7
      ambient_electrons_per_s: 1e5
      full_well_electrons: 30000
      conversion_gain_e_per_dn: 8
      read_noise_electrons: 4
      black_level_dn: 100
      adc_bits: 14
      shot_noise: false
      fpn_phase_rad: 0.02
      fpn_amplitude: 0.01
      fpn_correlation_px: 4
      thermal_drift_rad_per_s: 1e-4
      thermal_drift_tau_s: 120
      outlier_probability: 0.07
      clock_offset_ppm: -2.5
      fpn_seed: 9007199254740993
    capture:
      base_frequency_hz: 17.5e6
      order: 3
      exposure_s: 0.5e-3
      frame_rate_hz: 20
      phase_scheme: harmonic_cancellation
      phase_steps: 3
      zeroth_moment: unmodulated
      zeroth_frequency_hz: 1e6
      takes: 5
      heterodyne_cycles: -2
  - name: b
    sensor_id: 0
    width: 32
    height: 24
    capture: {base_frequency_hz: 20e6}
lights:
  - {name: la, device: a, power: 2.5, beam_half_angle_deg: 45}
  - {name: lamp, device: none, pose: {position: [0, 1, 2]}, power: 0.5}
  - {name: lb, device: b}
materials:
  - {name: skin, kind: lambertian, albedo: 0.6, subsurface: {sigma_m: 0.01, decay_m: 0.05}}
  - {name: glossy, kind: mirror, reflectance: 0.8, roughness_rad: 0.05}
objects:
  - {name: ball, shape: sphere, material: skin, radius: 0.2, pose: {position: [2, 0, 0]},
     motion: {velocity_mps: [0, 1, 0]}}
medium: {scattering_per_m: 0.1, absorption_per_m: 0.02, anisotropy: -0.3}
transient_cube: {path: transient_cube_example.npy, bin_width_m: 0.05, start_m: 2, scale: 3, camera: b}
synthetic_returns:
  - {path_length_m: 3, weight: 0.4, sigma_m: 0.02, decay_m: 0.1}
render: {max_bounces: 2, indirect_noise_target: 0.05, max_samples: 256, bin_width_m: 0.01, seed: 77}
)",
                              "all.yaml", base);
  EXPECT_EQ(s.name, "all");
  EXPECT_EQ(s.description, "every key");
  EXPECT_EQ(s.duration_s, 0.5);
  const CameraSpec& a = s.cameras[0];
  EXPECT_EQ(a.sensor_id, 2u);
  EXPECT_EQ(a.width, 64u);
  EXPECT_EQ(a.height, 48u);
  EXPECT_EQ(a.intrinsics.fx, 50);
  EXPECT_EQ(a.intrinsics.fy, 51);
  EXPECT_EQ(a.intrinsics.cx, 31.5);
  EXPECT_EQ(a.intrinsics.cy, 23.5);
  EXPECT_EQ(a.intrinsics.fov_deg, 60);
  EXPECT_EQ(a.pose.position.z, 1);
  EXPECT_EQ(a.motion.velocity_mps.x, 1);
  EXPECT_EQ(a.motion.angular_velocity_radps.z, 0.1);
  EXPECT_EQ(a.motion.pivot.z, 1);
  EXPECT_EQ(a.limits.light_min_hz, 10e6);
  EXPECT_EQ(a.limits.light_max_hz, 70e6);
  EXPECT_EQ(a.limits.sensor_max_hz, 90e6);
  EXPECT_EQ(a.sensor.light_waveform.shape, WaveformShape::triangle);
  EXPECT_EQ(a.sensor.light_waveform.harmonics, 9u);
  EXPECT_EQ(a.sensor.sensor_waveform.shape, WaveformShape::square);
  EXPECT_EQ(a.sensor.sensor_waveform.duty_cycle, 0.4);
  EXPECT_EQ(a.sensor.electrons_per_unit_per_s, 3e7);
  EXPECT_EQ(a.sensor.ambient_electrons_per_s, 1e5);
  EXPECT_EQ(a.sensor.full_well_electrons, 30000);
  EXPECT_EQ(a.sensor.conversion_gain_e_per_dn, 8);
  EXPECT_EQ(a.sensor.read_noise_electrons, 4);
  EXPECT_EQ(a.sensor.black_level_dn, 100);
  EXPECT_EQ(a.sensor.adc_bits, 14u);
  EXPECT_FALSE(a.sensor.shot_noise);
  EXPECT_EQ(a.sensor.fpn_phase_rad, 0.02);
  EXPECT_EQ(a.sensor.fpn_amplitude, 0.01);
  EXPECT_EQ(a.sensor.fpn_correlation_px, 4);
  EXPECT_EQ(a.sensor.thermal_drift_rad_per_s, 1e-4);
  EXPECT_EQ(a.sensor.thermal_drift_tau_s, 120);
  EXPECT_EQ(a.sensor.outlier_probability, 0.07);
  EXPECT_EQ(a.sensor.clock_offset_ppm, -2.5);
  EXPECT_EQ(a.sensor.fpn_seed, 9007199254740993u);  // 2^53 + 1: read as an integer, not a double
  EXPECT_EQ(a.capture.base_frequency_hz, 17.5e6);
  EXPECT_EQ(a.capture.order, 3u);
  EXPECT_EQ(a.capture.exposure_s, 0.5e-3);
  EXPECT_EQ(a.capture.frame_rate_hz, 20);
  EXPECT_EQ(a.capture.phase_scheme, PhaseScheme::harmonic_cancellation);
  EXPECT_EQ(a.capture.phase_steps, 3u);
  EXPECT_EQ(a.capture.zeroth_moment, ZerothMoment::unmodulated);
  EXPECT_EQ(a.capture.zeroth_frequency_hz, 1e6);
  EXPECT_EQ(a.capture.takes, 5u);
  EXPECT_EQ(a.capture.heterodyne_cycles, -2);
  EXPECT_EQ(s.lights[0].device, 0);
  EXPECT_EQ(s.lights[2].device, 1);
  EXPECT_TRUE(s.lights[0].colocated);
  EXPECT_EQ(s.lights[0].power, 2.5);
  EXPECT_EQ(s.lights[0].beam_half_angle_deg, 45);
  EXPECT_EQ(s.lights[1].device, -1);
  EXPECT_FALSE(s.lights[1].colocated);
  EXPECT_EQ(s.lights[1].pose.position.z, 2);
  ASSERT_TRUE(s.materials[0].subsurface.has_value());
  EXPECT_EQ(s.materials[0].subsurface->sigma_m, 0.01);
  EXPECT_EQ(s.materials[0].subsurface->decay_m, 0.05);
  EXPECT_EQ(s.materials[1].kind, MaterialKind::mirror);
  EXPECT_EQ(s.materials[1].reflectance, 0.8);
  EXPECT_EQ(s.materials[1].roughness_rad, 0.05);
  EXPECT_EQ(s.objects[0].shape, ShapeKind::sphere);
  EXPECT_EQ(s.objects[0].radius, 0.2);
  EXPECT_EQ(s.objects[0].material, 0u);
  EXPECT_EQ(s.objects[0].motion.velocity_mps.y, 1);
  ASSERT_TRUE(s.medium.has_value());
  EXPECT_EQ(s.medium->scattering_per_m, 0.1);
  EXPECT_EQ(s.medium->absorption_per_m, 0.02);
  EXPECT_EQ(s.medium->anisotropy, -0.3);
  ASSERT_TRUE(s.transient_cube.has_value());
  EXPECT_EQ(fs::path(s.transient_cube->path),
            (kScenes / "transient_cube_example.npy").lexically_normal());
  EXPECT_EQ(s.transient_cube->format, CubeFormat::npy);
  EXPECT_EQ(s.transient_cube->bin_width_m, 0.05);
  EXPECT_EQ(s.transient_cube->start_m, 2);
  EXPECT_EQ(s.transient_cube->scale, 3);
  EXPECT_EQ(s.transient_cube->camera, 1u);
  EXPECT_EQ(s.synthetic_returns[0].path_length_m, 3);
  EXPECT_EQ(s.synthetic_returns[0].weight, 0.4);
  EXPECT_EQ(s.synthetic_returns[0].sigma_m, 0.02);
  EXPECT_EQ(s.synthetic_returns[0].decay_m, 0.1);
  EXPECT_EQ(s.render.max_bounces, 2u);
  EXPECT_EQ(s.render.indirect_noise_target, 0.05);
  EXPECT_EQ(s.render.max_samples, 256u);
  EXPECT_EQ(s.render.bin_width_m, 0.01);
  EXPECT_EQ(s.render.seed, 77u);
}

// The hand computation in mirror_wall.yaml, redone from the loaded geometry with the image method
// (seed 000 Figs. 1, 6): the centre pixel's three optical path lengths.
TEST(SceneLoader, MirrorWallCentrePixelHasThreeReturns) {
  const Scene scene = load_scene((kScenes / "mirror_wall.yaml").string());
  ASSERT_EQ(scene.cameras.size(), 1u);
  const CameraSpec& cam = scene.cameras[0];
  EXPECT_EQ(cam.capture.base_frequency_hz, 23e6);
  EXPECT_EQ(cam.capture.order, 4u);
  ASSERT_TRUE(scene.lights[0].colocated);
  const glm::dvec3 light = cam.pose.position;
  const glm::dvec3 eye = cam.pose.position;
  const glm::dvec3 view = cam.pose.orientation * glm::dvec3(0, 0, 1);
  const ObjectSpec& wall = object_named(scene, "wall");
  const glm::dvec3 wall_normal = wall.pose.orientation * glm::dvec3(0, 0, 1);
  const double t = glm::dot(wall.pose.position - eye, wall_normal) / glm::dot(view, wall_normal);
  const glm::dvec3 w = eye + t * view;  // wall point of the centre pixel
  expect_near(w, {2.5, 0, 0}, 1e-12, "centre pixel wall point");
  const double back = glm::length(w - eye);
  EXPECT_NEAR(glm::length(w - light) + back, 5.0, 1e-9) << "direct";

  const auto via_mirror = [&](const std::string& name) {
    const ObjectSpec& m = object_named(scene, name);
    EXPECT_EQ(scene.materials[m.material].kind, MaterialKind::mirror);
    const glm::dvec3 n = m.pose.orientation * glm::dvec3(0, 0, 1);
    const glm::dvec3 image = light - 2.0 * glm::dot(light - m.pose.position, n) * n;
    // The segment image → wall point must cross the mirror rectangle, from its front side.
    const glm::dvec3 d = w - image;
    const double s = glm::dot(m.pose.position - image, n) / glm::dot(d, n);
    const glm::dvec3 hit = image + s * d;
    const glm::dvec3 local = glm::inverse(m.pose.orientation) * (hit - m.pose.position);
    EXPECT_GT(s, 0.0);
    EXPECT_LT(s, 1.0);
    EXPECT_LE(std::abs(local.x), m.size.x / 2) << name;
    EXPECT_LE(std::abs(local.y), m.size.y / 2) << name;
    EXPECT_GT(glm::dot(light - m.pose.position, n), 0.0) << name << ": light behind the mirror";
    return glm::length(d) + back;
  };
  const double a = via_mirror("mirror_a");
  const double b = via_mirror("mirror_b");
  EXPECT_NEAR(a, std::sqrt(2.5 * 2.5 + 2.6 * 2.6) + 2.5, 1e-9);
  EXPECT_NEAR(a, 6.1069, 1e-4);
  EXPECT_NEAR(b, std::sqrt(2.5 * 2.5 + 3.6 * 3.6) + 2.5, 1e-9);
  EXPECT_NEAR(b, 6.8829, 1e-4);
  // Three distinct returns, all within one unambiguous period c/f at 23 MHz.
  const double unambiguous = 299792458.0 / cam.capture.base_frequency_hz;
  EXPECT_GT(a - 5.0, 0.5);
  EXPECT_GT(b - a, 0.5);
  EXPECT_LT(b, unambiguous);
}

// corner.yaml: the 30° beam reaches the left wall's centre and misses the corner edge (36.9°).
TEST(SceneLoader, CornerBeamLightsOnlyTheLeftWall) {
  const Scene scene = load_scene((kScenes / "corner.yaml").string());
  ASSERT_EQ(scene.lights.size(), 1u);
  const LightSpec& light = scene.lights[0];
  EXPECT_FALSE(light.colocated);
  EXPECT_EQ(scene.render.max_bounces, 1u);
  const glm::dvec3 axis = light.pose.orientation * glm::dvec3(0, 0, 1);
  const auto angle_deg = [&](glm::dvec3 target) {
    const double c = glm::dot(glm::normalize(target - light.pose.position), axis);
    return glm::degrees(std::acos(std::clamp(c, -1.0, 1.0)));
  };
  EXPECT_NEAR(angle_deg(object_named(scene, "left_wall").pose.position), 0.0, 1e-6);
  // Corner edge points (2.5, 0, z) and the whole right wall lie outside the cone.
  const ObjectSpec& right = object_named(scene, "right_wall");
  for (double u = -0.5; u <= 0.5; u += 0.05)
    for (double v = -0.5; v <= 0.5; v += 0.05) {
      const glm::dvec3 p =
          right.pose.position +
          right.pose.orientation * glm::dvec3(u * right.size.x, v * right.size.y, 0);
      EXPECT_GT(angle_deg(p), light.beam_half_angle_deg + 5.0) << p.x << " " << p.y << " " << p.z;
    }
  EXPECT_NEAR(angle_deg({2.5, 0, 0}), glm::degrees(std::acos(0.8)), 1e-9);
}

// fig11b_emg.yaml: the SNR 70:1 of seed 000 Fig. 11, from the loaded sensor (see its comment):
// N = T·k·S_0·L_0·ΣW, σ = sqrt(N + ambient·T·S_0 + read²).
TEST(SceneLoader, Fig11SnrIsAbout70) {
  for (const char* name : {"fig11a_sparse.yaml", "fig11b_emg.yaml"}) {
    const Scene scene = load_scene((kScenes / name).string());
    const CameraSpec& cam = scene.cameras[0];
    double weight = 0;
    for (const auto& r : scene.synthetic_returns) weight += r.weight;
    const double s0_l0 = 0.25;  // sine light and gate in [0, 1]: DC coefficients 1/2 each
    const double signal =
        cam.capture.exposure_s * cam.sensor.electrons_per_unit_per_s * s0_l0 * weight;
    const double ambient = cam.sensor.ambient_electrons_per_s * cam.capture.exposure_s * 0.5;
    const double sigma = std::sqrt(
        signal + ambient + cam.sensor.read_noise_electrons * cam.sensor.read_noise_electrons);
    EXPECT_NEAR(signal / sigma, 70.0, 2.0) << name;
    EXPECT_EQ(cam.sensor.fpn_phase_rad, 0.0) << name;
    EXPECT_EQ(cam.sensor.fpn_amplitude, 0.0) << name;
    EXPECT_EQ(cam.sensor.light_waveform.shape, WaveformShape::sine) << name;
    EXPECT_EQ(cam.capture.order, 3u) << name;  // 23, 46, 69 MHz
    EXPECT_LE(cam.width * cam.height, 32u * 32u) << name;
    EXPECT_TRUE(scene.objects.empty()) << name;
  }
  const Scene emg = load_scene((kScenes / "fig11b_emg.yaml").string());
  ASSERT_EQ(emg.synthetic_returns.size(), 3u);
  for (const auto& r : emg.synthetic_returns) EXPECT_GT(r.decay_m, 0.0);
}

TEST(SceneLoader, SceneSpecificChoices) {
  const Scene projectile = load_scene((kScenes / "projectile.yaml").string());
  EXPECT_EQ(projectile.cameras[0].capture.heterodyne_cycles, 1);
  EXPECT_NEAR(glm::length(object_named(projectile, "projectile").motion.velocity_mps), 99.0, 0.05);
  EXPECT_GT(projectile.duration_s, 0.0);
  EXPECT_FALSE(projectile.is_static());

  const Scene fan = load_scene((kScenes / "fan.yaml").string());
  int blades = 0;
  for (const auto& o : fan.objects)
    if (o.name.rfind("blade_", 0) == 0) {
      ++blades;
      EXPECT_NEAR(glm::length(o.motion.angular_velocity_radps), 2 * M_PI * 20, 0.01);
    }
  EXPECT_EQ(blades, 4);
  // The loop holds whole revolutions.
  const double revolutions = fan.duration_s * 20.0;
  EXPECT_NEAR(revolutions, std::round(revolutions), 1e-9);

  for (const auto& [name, cameras] :
       {std::pair{"shared_room_2.yaml", 2u}, {"shared_room_4.yaml", 4u}}) {
    const Scene room = load_scene((kScenes / name).string());
    ASSERT_EQ(room.cameras.size(), cameras);
    ASSERT_EQ(room.lights.size(), cameras);
    std::vector<double> offsets;
    for (std::uint32_t i = 0; i < cameras; ++i) {
      EXPECT_EQ(room.lights[i].device, static_cast<int>(i));
      EXPECT_TRUE(room.lights[i].colocated);
      EXPECT_EQ(room.cameras[i].capture.base_frequency_hz,
                room.cameras[0].capture.base_frequency_hz);
      offsets.push_back(room.cameras[i].sensor.clock_offset_ppm);
    }
    std::sort(offsets.begin(), offsets.end());
    EXPECT_EQ(std::adjacent_find(offsets.begin(), offsets.end()), offsets.end())
        << "they must beat";
  }

  const Scene calibration = load_scene((kScenes / "calibration.yaml").string());
  ASSERT_EQ(calibration.synthetic_returns.size(), 1u);
  EXPECT_EQ(calibration.synthetic_returns[0].sigma_m, 0.0);  // a Dirac
  EXPECT_GT(calibration.cameras[0].sensor.fpn_phase_rad, 0.0);
  EXPECT_GT(calibration.cameras[0].sensor.fpn_amplitude, 0.0);

  const Scene fog = load_scene((kScenes / "fog.yaml").string());
  ASSERT_TRUE(fog.medium.has_value());
  EXPECT_GT(fog.medium->scattering_per_m, 0.0);

  const Scene cube = load_scene((kScenes / "transient_cube_example.yaml").string());
  ASSERT_TRUE(cube.transient_cube.has_value());
  EXPECT_TRUE(fs::is_regular_file(cube.transient_cube->path));
  EXPECT_LT(fs::file_size(cube.transient_cube->path), 1500000u);
  EXPECT_EQ(cube.transient_cube->format, CubeFormat::npy);
}

// End to end through the Simulator: the static reference scenes that render in about a second
// expose as their comments say — no pixel·quad saturates, the median is 1000–10000 e (neither
// clipped nor drowned in noise: shot-noise SNR 30–100 per quad) — and the mirror wall's centre
// pixel carries the three returns of the hand computation (ranges = path / 2).
TEST(SceneLoader, FastReferenceScenesExposeWellThroughTheSimulator) {
  auto raw = std::make_unique<msgs::RawFrame>();
  auto truth = std::make_unique<msgs::GroundTruth>();
  for (const char* name : {"mirror_wall.yaml", "fig11a_sparse.yaml", "fig11b_emg.yaml",
                           "calibration.yaml", "transient_cube_example.yaml"}) {
    SCOPED_TRACE(name);
    const Scene scene = load_scene((kScenes / name).string());
    Simulator simulator(scene, SimulatorOptions{});
    simulator.prepare();
    simulator.frame(0, *raw, *truth);
    const SensorSpec& sensor = simulator.camera_spec().sensor;
    const std::size_t pixels = std::size_t(raw->width) * raw->height;
    std::vector<double> electrons;
    for (std::size_t i = 0; i < pixels * raw->quad_count; ++i)
      electrons.push_back((raw->quad_images[i] - sensor.black_level_dn) *
                          sensor.conversion_gain_e_per_dn);
    std::nth_element(electrons.begin(), electrons.begin() + electrons.size() / 2, electrons.end());
    const double median = electrons[electrons.size() / 2];
    EXPECT_EQ(simulator.last_exposure().saturated_pixels, 0u);
    EXPECT_GT(median, 1000.0);
    EXPECT_LT(median, 10000.0);
    if (std::string(name) == "mirror_wall.yaml") {
      const std::size_t centre = std::size_t(raw->height / 2) * raw->width + raw->width / 2;
      ASSERT_EQ(truth->return_count[centre], 3u);
      const double expected[3] = {5.0 / 2, 6.1069 / 2, 6.8829 / 2};  // mirror_wall.yaml header
      for (std::size_t r = 0; r < 3; ++r)
        EXPECT_NEAR(truth->returns_range_m[r * pixels + centre], expected[r], 0.02) << r;
      std::size_t three = 0;
      for (std::size_t p = 0; p < pixels; ++p) three += truth->return_count[p] == 3;
      // The three-return band y ∈ [−1.35, 0.69] m covers about half of the visible wall.
      EXPECT_GT(three, pixels / 4);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input.

const std::string kValid = R"(cameras:
  - name: cam
    capture: {base_frequency_hz: 20e6, order: 4}
lights:
  - {name: laser, device: cam}
materials:
  - {name: wall, albedo: 0.8}
  - {name: mirror, kind: mirror, roughness_rad: 0}
objects:
  - {name: w, shape: plane, material: wall, pose: {position: [3, 0, 0], normal: [-1, 0, 0]}}
  - {name: m, shape: rectangle, material: mirror, size: [1, 1], pose: {position: [1, 1, 0], normal: [0, -1, 0]}}
  - {name: s, shape: sphere, material: wall, radius: 0.1, pose: {position: [2, 0, 0]}}
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos)
    throw std::logic_error("test setup: no '" + from + "' in the snippet");
  return text.replace(at, from.size(), to);
}

std::string error_of(const std::string& text, const std::string& base = kScenes.string()) {
  try {
    parse_scene(text, "sim/scenes/bad.yaml", base);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SceneLoader, ValidSnippetParses) {
  EXPECT_EQ(error_of(kValid), "(no error)");
}

struct BadCase {
  const char* what;
  std::string text;
  std::vector<std::string> expected;  // substrings of the message, in order
};

TEST(SceneLoader, BadSnippetsNameFileFieldAndValue) {
  const std::string cube =
      "transient_cube: {path: transient_cube_example.npy, bin_width_m: 0.05}\n";
  const std::vector<BadCase> cases = {
      {"unknown top-level key",
       replaced(kValid, "lights:", "lihgts:"),
       {"lihgts: unknown key (known: name, description", "did you mean lights?"}},
      {"unknown nested key",
       replaced(kValid, "order: 4", "order: 4, ful_well: 3"),
       {"cameras[0].capture.ful_well: unknown key (known: base_frequency_hz, order"}},
      {"unknown material (the lead's example)",
       replaced(kValid, "material: wall, radius", "material: steel, radius"),
       {"sim/scenes/bad.yaml: objects[2].material: unknown material \"steel\" (known: wall, "
        "mirror)"}},
      {"negative albedo",
       replaced(kValid, "albedo: 0.8", "albedo: -0.1"),
       {"materials[0].albedo: must be in [0, 1] (value: -0.1)"}},
      {"albedo above 1",
       replaced(kValid, "albedo: 0.8", "albedo: 1.2"),
       {"materials[0].albedo: must be in [0, 1] (value: 1.2)"}},
      {"order 9",
       replaced(kValid, "order: 4", "order: 9"),
       {"cameras[0].capture.order: must be in 1..8 (value: 9)"}},
      {"resolution 1000x1000",
       replaced(kValid, "name: cam\n", "name: cam\n    width: 1000\n    height: 1000\n"),
       {"cameras[0].width: must be in 1..640 (value: 1000)"}},
      {"zero height",
       replaced(kValid, "name: cam\n", "name: cam\n    height: 0\n"),
       {"cameras[0].height: must be in 1..480 (value: 0)"}},
      {"frequency above the light limit",
       replaced(kValid, "base_frequency_hz: 20e6", "base_frequency_hz: 30e6"),
       {"cameras[0].capture.base_frequency_hz: base_frequency_hz x order = 120000000 Hz is above "
        "limits.light_max_hz = 80000000 Hz (value: 30000000)"}},
      {"frequency below the light limit",
       replaced(kValid, "base_frequency_hz: 20e6", "base_frequency_hz: 5e6"),
       {"cameras[0].capture.base_frequency_hz: below the light's lowest", "(value: 5000000)"}},
      {"unit in the key",
       replaced(kValid, "base_frequency_hz: 20e6", "base_frequency_mhz: 20"),
       {"cameras[0].capture.base_frequency_mhz: unknown key", "write base_frequency_hz",
        "multiply by 1e6"}},
      {"missing cube file",
       kValid + "transient_cube: {path: nowhere.npy}\n",
       {"transient_cube.path: file not found (value: \"", "nowhere.npy\")"}},
      {"cube bin width 0",
       replaced(kValid, "name: cam\n", "name: cam\n    width: 32\n    height: 24\n") +
           replaced(cube, "0.05", "0"),
       {"transient_cube.bin_width_m: must be > 0 (value: 0)"}},
      {"cube shape does not fit the camera",
       kValid + cube,
       {"transient_cube.path: cube shape (24, 32, 128) does not fit camera \"cam\": expected "
        "(height "
        "240, width 320, bins) (value: \"",
        "transient_cube_example.npy\")"}},
      {"bad enum name",
       replaced(kValid, "order: 4", "order: 4, phase_scheme: arcos"),
       {"cameras[0].capture.phase_scheme: unknown value (known: single, harmonic_cancellation, "
        "arccos) (value: \"arcos\")"}},
      {"bad shape",
       replaced(kValid, "shape: sphere", "shape: cylinder"),
       {"objects[2].shape: unknown value (known: plane, rectangle, box, sphere) (value: "
        "\"cylinder\")"}},
      {"device names no camera",
       replaced(kValid, "device: cam", "device: cam7"),
       {"lights[0].device: unknown camera \"cam7\" (known: cam)"}},
      {"negative roughness",
       replaced(kValid, "roughness_rad: 0", "roughness_rad: -0.1"),
       {"materials[1].roughness_rad: must be >= 0 (value: -0.1)"}},
      {"zero radius",
       replaced(kValid, "radius: 0.1", "radius: 0"),
       {"objects[2].radius: must be > 0 (value: 0)"}},
      {"non-unit quaternion",
       replaced(kValid, "position: [2, 0, 0]",
                "position: [2, 0, 0], orientation_xyzw: [0, 0, 0, 2]"),
       {"objects[2].pose.orientation_xyzw: not a unit quaternion (norm 2) (value: [0, 0, 0, 2])"}},
      {"adc bits 17",
       replaced(kValid, "name: cam\n", "name: cam\n    sensor: {adc_bits: 17}\n"),
       {"cameras[0].sensor.adc_bits: must be in 1..16 (value: 17)"}},
      {"negative read noise",
       replaced(kValid, "name: cam\n", "name: cam\n    sensor: {read_noise_electrons: -1}\n"),
       {"cameras[0].sensor.read_noise_electrons: must be >= 0 (value: -1)"}},
      {"negative fpn seed",
       replaced(kValid, "name: cam\n", "name: cam\n    sensor: {fpn_seed: -3}\n"),
       {"cameras[0].sensor.fpn_seed: must be in 0..9223372036854775807"}},
      {"outlier probability 1.5",
       replaced(kValid, "name: cam\n", "name: cam\n    sensor: {outlier_probability: 1.5}\n"),
       {"cameras[0].sensor.outlier_probability: must be in [0, 1] (value: 1.5)"}},
      {"negative exposure",
       replaced(kValid, "order: 4", "order: 4, exposure_s: -1e-3"),
       {"cameras[0].capture.exposure_s: must be > 0 (value: -0.001)"}},
      {"HG anisotropy 1",
       kValid + "medium: {scattering_per_m: 0.1, anisotropy: 1}\n",
       {"medium.anisotropy: must be in (-1, 1) (value: 1)"}},
      {"more than 36 quads",
       replaced(kValid, "capture: {base_frequency_hz: 20e6, order: 4}",
                "limits: {light_min_hz: 5e6}\n    capture: {base_frequency_hz: 10e6, order: 8, "
                "heterodyne_cycles: 1, frame_rate_hz: 10}"),
       {"cameras[0].capture.order: needs 40 quads per frame, more than Limits.MAX_QUADS = 36",
        "(value: 8)"}},
      {"nine lights",
       replaced(kValid, "  - {name: laser, device: cam}\n",
                [] {
                  std::string s;
                  for (int i = 0; i < 9; ++i) s += "  - {device: cam}\n";
                  return s;
                }()),
       {"lights: must be in 1..8 (value: 9)"}},
      {"five cameras",
       replaced(kValid, "lights:",
                "  - {name: c1}\n  - {name: c2}\n  - {name: c3}\n  - {name: c4}\nlights:"),
       {"cameras: must be in 1..4 (value: 5)"}},
      {"nothing to see",
       kValid.substr(0, kValid.find("objects:")),
       {"objects: the scene has nothing to see"}},
      {"not an integer",
       replaced(kValid, "order: 4", "order: four"),
       {"cameras[0].capture.order: expected an integer (value: \"four\")"}},
      {"not a number",
       replaced(kValid, "albedo: 0.8", "albedo: .nan"),
       {"materials[0].albedo: expected a number (value: \".nan\")"}},
      {"duplicate key",
       replaced(kValid, "albedo: 0.8", "albedo: 0.8, albedo: 0.5"),
       {"materials[0].albedo: duplicate key"}},
      {"placed light without pose",
       replaced(kValid, "device: cam}", "device: cam, colocated: false}"),
       {"lights[0].pose: missing: a light with colocated: false needs a pose"}},
      {"rectangle without size",
       replaced(kValid, "size: [1, 1], ", ""),
       {"objects[1].size: missing (required)"}},
      {"vector of two",
       replaced(kValid, "position: [3, 0, 0]", "position: [3, 0]"),
       {"objects[0].pose.position: expected a list of three numbers [x, y, z] (value: a list)"}},
      {"up parallel to the view",
       replaced(kValid, "name: cam\n",
                "name: cam\n    pose: {look_at: [0, 0, 5], up: [0, 0, 1]}\n"),
       {"cameras[0].pose.up: up is parallel to the view direction"}},
      {"duplicate object name",
       replaced(kValid, "{name: s,", "{name: w,"),
       {"objects[2].name: duplicate object name (value: \"w\")"}},
      {"synthetic returns lit by an unmodulated lamp",
       replaced(kValid, "{name: laser, device: cam}", "{name: lamp, device: none, pose: {}}") +
           "synthetic_returns: [{path_length_m: 2}]\n",
       {"lights[0].device: synthetic_returns are lit by light 0, which camera 0 must modulate "
        "(value: -1)"}},
      {"YAML syntax error keeps line and column",
       "cameras:\n  - name: cam\n    width: [320\nlights: []\n",
       {"sim/scenes/bad.yaml: line ", "YAML syntax error"}},
      {"top level not a mapping",
       "- 1\n- 2\n",
       {"(top level): expected a mapping (value: a list)"}},
      {"empty file", "", {"sim/scenes/bad.yaml: empty scene file"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string message = error_of(c.text);
    EXPECT_EQ(message.rfind("sim/scenes/bad.yaml: ", 0), 0u) << message;
    std::size_t from = 0;
    for (const auto& part : c.expected) {
      const auto at = message.find(part, from);
      EXPECT_NE(at, std::string::npos) << "expected \"" << part << "\" in: " << message;
      if (at != std::string::npos) from = at + part.size();
    }
  }
  // A light in a multi-camera scene must name its camera.
  const std::string two =
      replaced(kValid, "lights:", "  - {name: other, capture: {base_frequency_hz: 20e6}}\nlights:");
  EXPECT_NE(error_of(replaced(two, "{name: laser, device: cam}", "{name: laser}"))
                .find("lights[0].device: missing: name the camera that modulates this light "
                      "(known: cam, other)"),
            std::string::npos);
}

TEST(SceneLoader, YamlSyntaxErrorReportsItsLine) {
  // The unclosed flow sequence on line 3 is detected where the next mapping key starts.
  const std::string message = error_of("cameras:\n  - name: cam\n    width: [320\nlights: []\n");
  EXPECT_NE(message.find("YAML syntax error"), std::string::npos) << message;
  const auto at = message.find("line ");
  ASSERT_NE(at, std::string::npos) << message;
  const int line = std::stoi(message.substr(at + 5));
  EXPECT_GE(line, 3) << message;
  EXPECT_LE(line, 4) << message;
  const std::string tab = error_of("cameras:\n  - name: cam\n\t width: 3\n");
  EXPECT_NE(tab.find("line 3"), std::string::npos) << tab;
}

TEST(SceneLoader, MissingSceneFile) {
  try {
    load_scene("sim/scenes/does_not_exist.yaml");
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()), "sim/scenes/does_not_exist.yaml: scene file not found");
  }
}

TEST(SceneLoader, ValidateSceneBuiltInCode) {
  Scene scene;
  scene.cameras.push_back(CameraSpec{});
  scene.cameras[0].name = "cam";
  // scene.hpp's default capture (23 MHz, m = 4 → 92 MHz) exceeds its default light limit
  // (80 MHz, OPT8241): a scene must choose.
  EXPECT_THROW(validate_scene(scene), SceneError);
  scene.cameras[0].capture.base_frequency_hz = 20e6;
  scene.lights.push_back(LightSpec{});
  scene.synthetic_returns.push_back(SyntheticReturnSpec{2.0, 0.5, 0, 0});
  EXPECT_NO_THROW(validate_scene(scene));
  scene.lights[0].device = 3;
  try {
    validate_scene(scene);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("<scene>: lights[0].device: names no camera"),
              std::string::npos)
        << e.what();
  }
  scene.lights[0].device = 0;
  scene.cameras[0].pose.orientation = glm::dquat(2, 0, 0, 0);
  EXPECT_THROW(validate_scene(scene), SceneError);
  scene.cameras[0].pose.orientation = glm::dquat(1, 0, 0, 0);
  scene.cameras[0].sensor.full_well_electrons = std::nan("");
  EXPECT_THROW(validate_scene(scene), SceneError);
  scene.cameras[0].sensor.full_well_electrons = 20000;
  // The b_0 quads at 900 kHz are exempt from light_min_hz (seed 000 Sec. 6).
  scene.cameras[0].capture.zeroth_frequency_hz = 0.9e6;
  EXPECT_NO_THROW(validate_scene(scene));
}

// Mutated reference scenes: each must parse or throw SceneError, never crash or throw anything
// else.
TEST(SceneLoader, MutationFuzzNeverCrashes) {
  std::mt19937_64 random(20261212);
  const std::string alphabet = ":-[]{}#&*!|>'\"%@`,?\n\t 0123456789.eE+-abcxyz_\\";
  std::size_t parsed = 0, rejected = 0;
  for (const auto& path : reference_scenes()) {
    const std::string original = read_text(path);
    for (int iteration = 0; iteration < 150; ++iteration) {
      std::string text = original;
      const int edits = 1 + static_cast<int>(random() % 4);
      for (int e = 0; e < edits && !text.empty(); ++e) {
        const std::size_t at = random() % text.size();
        switch (random() % 6) {
          case 0:
            text[at] = alphabet[random() % alphabet.size()];
            break;
          case 1:
            text.erase(at, 1 + random() % 40);
            break;
          case 2:
            text.insert(at, 1, static_cast<char>(random() % 256));
            break;
          case 3: {  // duplicate a line
            const std::size_t begin =
                text.rfind('\n', at) == std::string::npos ? 0 : text.rfind('\n', at);
            const std::size_t end = text.find('\n', at);
            text.insert(begin,
                        text.substr(begin, (end == std::string::npos ? text.size() : end) - begin));
            break;
          }
          case 4: {  // swap a number for an extreme one
            const char* extremes[] = {
                "-1", "0", "1e308", "-1e308", "nan", "99999999999999999999", "1e-320"};
            text.insert(at, extremes[random() % 7]);
            break;
          }
          default:
            text.erase(at);  // truncate
            break;
        }
      }
      try {
        parse_scene(text, path.filename().string(), kScenes.string());
        ++parsed;
      } catch (const SceneError& e) {
        ++rejected;
        EXPECT_EQ(std::string(e.what()).rfind(path.filename().string() + ": ", 0), 0u) << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "non-SceneError " << e.what() << "\n--- input ---\n" << text;
      }
    }
  }
  EXPECT_GT(rejected, 100u);
  EXPECT_GT(parsed, 10u);  // some mutations only touch comments or values within range
  // Pathological nesting and binary garbage.
  EXPECT_THROW(parse_scene(std::string(100000, '['), "deep.yaml"), SceneError);
  EXPECT_THROW(parse_scene(std::string("\0\xff\xfe\x01:", 5), "binary.yaml"), SceneError);
  EXPECT_THROW(parse_scene("cameras: &a [*a]\n", "alias.yaml"), SceneError);
}

// scene_lookup.hpp: a camera by index or name; the pipeline nodes' fallback to a one-camera
// scene's only camera whatever the name.
TEST(SceneLookup, CameraByIndexOrNameAndTheOnlyCameraFallback) {
  Scene two;
  two.cameras.resize(2);
  two.cameras[0].name = "tof0";
  two.cameras[1].name = "tof1";
  EXPECT_EQ(find_camera(two, "tof1"), 1u);
  EXPECT_EQ(find_camera(two, "1"), 1u);
  EXPECT_EQ(find_camera(two, "2"), std::nullopt);
  EXPECT_EQ(find_camera_or_only(two, "camera0"), std::nullopt);  // two cameras: no guess
  EXPECT_EQ(find_camera_or_only(two, "tof1"), 1u);
  Scene one;
  one.cameras.resize(1);
  one.cameras[0].name = "tof0";
  EXPECT_EQ(find_camera(one, "camera0"), std::nullopt);
  EXPECT_EQ(find_camera_or_only(one, "camera0"), 0u);
  EXPECT_EQ(find_camera_or_only(Scene{}, "tof0"), std::nullopt);
}

}  // namespace
}  // namespace tofpipe::sim
