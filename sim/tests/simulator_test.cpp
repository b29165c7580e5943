// The simulation loop (simulator.hpp): the same seed gives identical RawFrame bytes and ground
// truth, another seed other noise; frame headers and sizes; ground truth of a wall in b_0 units
// (scene.hpp photometric scale w = P·ρ/π·cos θ/d², times SensorModel::zeroth_moment_gain); the
// strongest four returns ordered by path length; a loop repeats its geometry; a rejected plan
// leaves the old one in force; frame() allocates nothing for a static scene once prepared.
#include "tofpipe/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>

#include "../../core/tests/allocation_counter.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/sim/capture_plan.hpp"

namespace tofpipe::sim {
namespace {

using msgs::Limits;

constexpr double kWallDistanceM = 2.0;
constexpr double kLightPower = 1.0;
constexpr double kAlbedo = 0.8;

/// A 32×24 camera at the origin looking along +z at a Lambertian wall z = 2 m.
Scene wall_scene(std::uint64_t seed = 1) {
  Scene s;
  s.name = "test_wall";
  CameraSpec cam;
  cam.name = "tof_test";
  cam.sensor_id = 3;
  cam.width = 32;
  cam.height = 24;
  cam.intrinsics.fov_deg = 40.0;
  cam.capture.base_frequency_hz = 20e6;
  cam.capture.order = 2;
  cam.capture.exposure_s = 1e-3;
  cam.capture.frame_rate_hz = 32.0;  // period 1/32 s, exact in binary (the loop test)
  s.cameras.push_back(cam);
  s.lights.push_back(
      LightSpec{.name = "laser", .device = 0, .colocated = true, .power = kLightPower});
  MaterialSpec wall;
  wall.name = "wall";
  wall.albedo = kAlbedo;
  s.materials.push_back(wall);
  ObjectSpec plane;
  plane.name = "wall";
  plane.shape = ShapeKind::plane;
  plane.pose.position = glm::dvec3(0.0, 0.0, kWallDistanceM);
  plane.pose.orientation = glm::dquat(0.0, 1.0, 0.0, 0.0);  // 180° about x: normal −z
  plane.material = 0;
  s.objects.push_back(plane);
  s.render.max_bounces = 0;
  s.render.seed = seed;
  return s;
}

/// The wall scene with a small sphere moving across, looping every 0.25 s.
Scene moving_scene(bool loop_geometry = true) {
  Scene s = wall_scene();
  s.name = "test_moving";
  s.duration_s = loop_geometry ? 0.25 : 0.0;
  ObjectSpec ball;
  ball.name = "ball";
  ball.shape = ShapeKind::sphere;
  ball.radius = 0.2;
  ball.pose.position = glm::dvec3(-0.4, 0.0, 1.5);
  ball.motion.velocity_mps = glm::dvec3(3.2, 0.0, 0.0);  // crosses the view in 0.25 s
  ball.material = 0;
  s.objects.push_back(ball);
  return s;
}

struct Frame {
  std::unique_ptr<msgs::RawFrame> raw = std::make_unique<msgs::RawFrame>();
  std::unique_ptr<msgs::GroundTruth> truth = std::make_unique<msgs::GroundTruth>();
};

std::size_t pixels_of(const msgs::RawFrame& raw) {
  return std::size_t(raw.width) * raw.height;
}

bool same_raw(const msgs::RawFrame& a, const msgs::RawFrame& b) {
  if (a.width != b.width || a.height != b.height || a.quad_count != b.quad_count) return false;
  const std::size_t n = a.quad_count * pixels_of(a);
  return std::memcmp(&a.header, &b.header, sizeof a.header) == 0 &&
         a.saturation_level == b.saturation_level &&
         std::memcmp(a.quads.data(), b.quads.data(), sizeof a.quads) == 0 &&
         std::memcmp(a.quad_images.data(), b.quad_images.data(), n * sizeof(std::uint16_t)) == 0;
}

bool same_truth_planes(const msgs::GroundTruth& a, const msgs::GroundTruth& b) {
  const std::size_t n = std::size_t(a.width) * a.height;
  const auto eq = [n](const auto& x, const auto& y, std::size_t planes = 1) {
    return std::memcmp(x.data(), y.data(), planes * n * sizeof(x[0])) == 0;
  };
  return a.width == b.width && a.height == b.height && a.return_count_max == b.return_count_max &&
         eq(a.range_m, b.range_m) && eq(a.velocity_mps, b.velocity_mps) && eq(a.direct, b.direct) &&
         eq(a.indirect, b.indirect) && eq(a.return_count, b.return_count) &&
         eq(a.returns_range_m, b.returns_range_m, Limits::MAX_RETURNS) &&
         eq(a.returns_weight, b.returns_weight, Limits::MAX_RETURNS);
}

TEST(Simulator, TheSameSeedGivesIdenticalFramesAndAnotherSeedOtherNoise) {
  Simulator a(wall_scene(7), {});
  Simulator b(wall_scene(7), {});
  Simulator c(wall_scene(8), {});
  a.prepare();
  b.prepare();
  c.prepare();
  Frame fa, fb, fc;
  for (std::uint64_t i : {0ULL, 1ULL, 5ULL}) {
    a.frame(i, *fa.raw, *fa.truth, 1000 + i);
    b.frame(i, *fb.raw, *fb.truth, 1000 + i);
    c.frame(i, *fc.raw, *fc.truth, 1000 + i);
    EXPECT_TRUE(same_raw(*fa.raw, *fb.raw)) << "frame " << i;
    EXPECT_TRUE(same_truth_planes(*fa.truth, *fb.truth)) << "frame " << i;
    EXPECT_FALSE(same_raw(*fa.raw, *fc.raw)) << "frame " << i << ": seed 8 gave seed 7's noise";
    EXPECT_TRUE(same_truth_planes(*fa.truth, *fc.truth)) << "ground truth has no noise";
  }
  // Frames of one run differ (noise is re-drawn per frame) …
  Frame f0, f1;
  a.frame(0, *f0.raw, *f0.truth, 1000);
  a.frame(1, *f1.raw, *f1.truth, 1000);
  f1.raw->header.sequence = 0;
  EXPECT_FALSE(same_raw(*f0.raw, *f1.raw));
  // … and replaying a frame index gives the same frame.
  Frame again;
  a.frame(5, *again.raw, *again.truth, 1005);
  b.frame(5, *fb.raw, *fb.truth, 1005);
  EXPECT_TRUE(same_raw(*again.raw, *fb.raw));
}

TEST(Simulator, PrepareFromAnotherSimulatorGivesItsFramesWithoutRendering) {
  Simulator a(wall_scene(9), {});
  a.prepare();
  Simulator b(wall_scene(9), {});
  b.prepare_from(a);
  EXPECT_EQ(b.render_statistics().direct_returns, 0U) << "b rendered nothing itself";
  Frame fa, fb;
  for (std::uint64_t i : {0ULL, 3ULL}) {
    a.frame(i, *fa.raw, *fa.truth, 7);
    b.frame(i, *fb.raw, *fb.truth, 7);
    EXPECT_TRUE(same_raw(*fa.raw, *fb.raw)) << i;
    EXPECT_TRUE(same_truth_planes(*fa.truth, *fb.truth)) << i;
  }
  Simulator unprepared(wall_scene(9), {});
  Simulator c(moving_scene(), {});
  EXPECT_THROW(c.prepare_from(unprepared), std::invalid_argument);
  EXPECT_THROW(c.prepare_from(a), std::invalid_argument);  // another scene
}

TEST(Simulator, FramesCarryTheHeaderSizesAndQuadsOfThePlan) {
  Simulator sim(wall_scene(), {});
  sim.prepare();
  Frame f;
  const std::uint64_t stamp = 5'000'000'000ULL;
  sim.frame(42, *f.raw, *f.truth, stamp);
  const msgs::RawFrame& raw = *f.raw;
  EXPECT_EQ(raw.header.sequence, 42U);
  EXPECT_EQ(raw.header.sensor_id, 3U);
  EXPECT_EQ(raw.header.capture_plan_id, 1U);
  EXPECT_EQ(raw.header.stamp_capture_ns, stamp);
  EXPECT_EQ(msgs::get_string(raw.header.frame_id), "tof_test_optical");
  EXPECT_EQ(raw.width, 32U);
  EXPECT_EQ(raw.height, 24U);
  EXPECT_EQ(raw.quad_count, 4U + 2U * 4U);
  EXPECT_EQ(raw.saturation_level, 4095U);  // 12-bit ADC
  EXPECT_EQ(f.truth->header.sequence, 42U);
  EXPECT_EQ(f.truth->width, 32U);
  const msgs::CapturePlan& plan = sim.plan();
  for (std::uint32_t q = 0; q < raw.quad_count; ++q) {
    const msgs::QuadSettings& expected = plan_quad(plan, 0, 0, q);
    EXPECT_EQ(raw.quads[q].light_frequency_hz, expected.light_frequency_hz);
    EXPECT_EQ(raw.quads[q].phase_rad, expected.phase_rad);
    // Exposure starts: first mid-exposure at the capture stamp, then one slot per quad.
    const double start_ns = stamp - 0.5e9 * expected.exposure_s + q * plan.slot_duration_s * 1e9;
    EXPECT_NEAR(static_cast<double>(raw.quads[q].stamp_exposure_start_ns), start_ns, 2.0);
  }
  EXPECT_EQ(raw.quads[raw.quad_count].exposure_s, 0.0F);  // unused entries zeroed
  // Every DN inside the ADC range, and the wall is lit (not all black level).
  double sum = 0;
  for (std::size_t i = 0; i < raw.quad_count * pixels_of(raw); ++i) {
    EXPECT_LE(raw.quad_images[i], raw.saturation_level);
    sum += raw.quad_images[i];
  }
  EXPECT_GT(sum / (raw.quad_count * pixels_of(raw)), 64.0 + 10.0);
  EXPECT_DOUBLE_EQ(sim.frame_period_s(), 1.0 / 32.0);
}

TEST(Simulator, GroundTruthOfAWallIsItsRangeAndDirectWeightInB0Units) {
  Simulator sim(wall_scene(), {});
  sim.prepare();
  Frame f;
  sim.frame(0, *f.raw, *f.truth);
  const msgs::GroundTruth& gt = *f.truth;
  const double gain = sim.zeroth_moment_gain();
  ASSERT_GT(gain, 0.0);
  const CameraSpec& cam = sim.camera_spec();
  // Pinhole rays: a pixel at (x, y) sees the wall at range d/cos θ, cos θ = 1/|(u, v, 1)|, with
  // the photometric weight P·ρ/π·cos θ/(d/cos θ)² (scene.hpp: colocated light, incidence = view).
  const double fx =
      0.5 * cam.width / std::tan(0.5 * cam.intrinsics.fov_deg * std::numbers::pi / 180.0);
  double mean_error = 0;
  for (std::uint32_t y = 0; y < gt.height; ++y) {
    for (std::uint32_t x = 0; x < gt.width; ++x) {
      const std::size_t p = y * gt.width + x;
      const double u = (x + 0.5 - 0.5 * cam.width) / fx;
      const double v = (y + 0.5 - 0.5 * cam.height) / fx;
      const double cos_theta = 1.0 / std::sqrt(1.0 + u * u + v * v);
      const double range = kWallDistanceM / cos_theta;
      const double weight = kLightPower * kAlbedo / std::numbers::pi * cos_theta / (range * range);
      ASSERT_NEAR(gt.range_m[p], range, 2e-3 * range) << x << "," << y;
      ASSERT_NEAR(gt.direct[p], weight * gain, 2e-3 * weight * gain) << x << "," << y;
      EXPECT_EQ(gt.indirect[p], 0.0F);
      EXPECT_EQ(gt.velocity_mps[p], 0.0F);
      ASSERT_EQ(gt.return_count[p], 1);
      EXPECT_FLOAT_EQ(gt.returns_range_m[p], gt.range_m[p]);  // colocated: path / 2
      EXPECT_FLOAT_EQ(gt.returns_weight[p], gt.direct[p]);
      EXPECT_EQ(gt.returns_weight[std::size_t(gt.width) * gt.height + p],
                0.0F);  // plane 1 unused
      mean_error += gt.range_m[p] - range;
    }
  }
  EXPECT_EQ(gt.return_count_max, 1U);
  EXPECT_LT(std::abs(mean_error / (gt.width * gt.height)), 1e-4);
}

TEST(Simulator, GroundTruthKeepsTheStrongestFourReturnsInPathOrder) {
  Scene s = wall_scene();
  s.objects.clear();
  s.materials.clear();
  s.cameras[0].width = 4;
  s.cameras[0].height = 2;
  // Five synthetic returns (seed 000 Fig. 11 style); the weakest (0.05 at 7 m) is dropped.
  s.synthetic_returns = {{.path_length_m = 7.0, .weight = 0.05},
                         {.path_length_m = 3.0, .weight = 0.4},
                         {.path_length_m = 5.0, .weight = 0.2, .sigma_m = 0.05, .decay_m = 0.1},
                         {.path_length_m = 4.0, .weight = 0.1},
                         {.path_length_m = 6.0, .weight = 0.3}};
  Simulator sim(s, {});
  sim.prepare();
  Frame f;
  sim.frame(0, *f.raw, *f.truth);
  const msgs::GroundTruth& gt = *f.truth;
  const double g = sim.zeroth_moment_gain();
  const std::size_t pixels = 8;
  EXPECT_EQ(gt.return_count_max, 4U);
  for (std::size_t p = 0; p < pixels; ++p) {
    EXPECT_EQ(gt.return_count[p], 5);
    const float ranges[] = {1.5F, 2.0F, 2.5F, 3.0F};
    const double weights[] = {0.4, 0.1, 0.2, 0.3};
    for (std::size_t r = 0; r < 4; ++r) {
      EXPECT_FLOAT_EQ(gt.returns_range_m[r * pixels + p], ranges[r]) << r;
      EXPECT_NEAR(gt.returns_weight[r * pixels + p], weights[r] * g, 1e-5 * g) << r;
    }
  }
}

TEST(Simulator, ALoopRepeatsItsGeometryWhileTheNoiseGoesOn) {
  Simulator looping(moving_scene(true), {.camera = 0, .loop = true});
  looping.prepare();
  EXPECT_DOUBLE_EQ(looping.scene_time_s(8), 0.0);  // 8 / 32 s = 0.25 s = duration
  EXPECT_DOUBLE_EQ(looping.scene_time_s(9), 1.0 / 32.0);
  Frame f0, f4, f8;
  looping.frame(0, *f0.raw, *f0.truth);
  looping.frame(4, *f4.raw, *f4.truth);
  looping.frame(8, *f8.raw, *f8.truth);
  EXPECT_TRUE(same_truth_planes(*f0.truth, *f8.truth)) << "frame 8 wraps to scene time 0";
  EXPECT_FALSE(same_truth_planes(*f0.truth, *f4.truth)) << "the ball moved by frame 4";
  f8.raw->header.sequence = 0;
  EXPECT_FALSE(same_raw(*f0.raw, *f8.raw)) << "noise is drawn per frame index, not per scene time";
  // The moving ball: some pixels of frame 4 see it approach or recede? It moves sideways
  // (velocity ⊥ the axis), so its radial velocity is the projection: nonzero off-centre.
  bool any_velocity = false;
  for (std::size_t p = 0; p < 32 * 24; ++p) any_velocity |= f4.truth->velocity_mps[p] != 0.0F;
  EXPECT_TRUE(any_velocity);

  Simulator straight(moving_scene(true), {.camera = 0, .loop = false});
  EXPECT_DOUBLE_EQ(straight.scene_time_s(8), 0.25);
  Frame g0, g8;
  straight.frame(0, *g0.raw, *g0.truth);
  straight.frame(8, *g8.raw, *g8.truth);
  EXPECT_FALSE(same_truth_planes(*g0.truth, *g8.truth)) << "without loop the ball goes on";
}

TEST(Simulator, ARejectedPlanKeepsTheOldOneAndAnAcceptedOneAppliesAtTheNextFrame) {
  Simulator sim(wall_scene(), {});
  sim.prepare();
  const msgs::CapturePlan before = sim.plan();
  auto bad = std::make_unique<msgs::CapturePlan>(before);
  bad->device_count = 2;
  const std::string why = sim.set_plan(*bad);
  EXPECT_NE(why.find("device_count 2"), std::string::npos) << why;
  EXPECT_EQ(std::memcmp(&sim.plan(), &before, sizeof before), 0);
  auto too_fast = std::make_unique<msgs::CapturePlan>(before);
  plan_quad(*too_fast, 0, 0, 5).light_frequency_hz = 200e6;
  EXPECT_NE(sim.set_plan(*too_fast).find("above the light limit"), std::string::npos);
  Frame f;
  sim.frame(0, *f.raw, *f.truth);
  EXPECT_EQ(f.raw->header.capture_plan_id, 1U);
  EXPECT_EQ(f.raw->quads[5].light_frequency_hz, 20e6);

  // A good plan: harmonic 1 at 30 MHz, plan id 5.
  auto good = std::make_unique<msgs::CapturePlan>(before);
  good->plan_id = 5;
  for (std::uint32_t q = 4; q < 8; ++q) {
    plan_quad(*good, 0, 0, q).light_frequency_hz = 30e6;
    plan_quad(*good, 0, 0, q).sensor_frequency_hz = 30e6;
  }
  EXPECT_EQ(sim.set_plan(*good), "");
  sim.frame(1, *f.raw, *f.truth);
  EXPECT_EQ(f.raw->header.capture_plan_id, 5U);
  EXPECT_EQ(f.raw->quads[5].light_frequency_hz, 30e6);
  EXPECT_EQ(sim.plan().plan_id, 5U);
}

TEST(Simulator, FramesOfAStaticSceneAllocateNothingOncePrepared) {
  Simulator sim(wall_scene(), {});
  sim.prepare();
  Frame f;
  sim.frame(0, *f.raw, *f.truth, 1);  // warm-up outside the count
  g_allocations = 0;
  g_count_allocations = true;
  for (std::uint64_t i = 1; i <= 20; ++i) sim.frame(i, *f.raw, *f.truth, 1 + i);
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(Simulator, BadConfigurationsThrowNamingTheProblem) {
  EXPECT_THROW(Simulator(wall_scene(), {.camera = 1}), std::invalid_argument);
  Scene big = wall_scene();
  big.cameras[0].width = 800;
  EXPECT_ANY_THROW(Simulator(big, {}));
}

}  // namespace
}  // namespace tofpipe::sim
