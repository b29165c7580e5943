// Default capture plans (capture_plan.hpp): the quad order of each ZerothMoment mode and order m
// (four buckets ψ = 0, 90°, 180°, 270°, seed 002 Eqs. 1–5), orthogonal heterodyne quads with
// f·T and f_f·T integral (seed 002 Eq. 6), slot timing, limits, and the light drives of two
// cameras exposing in the same slots (what makes them interfere, seed 002 Eqs. 9–10, Fig. 6).
#include "tofpipe/sim/capture_plan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::sim {
namespace {

using msgs::Limits;

CameraSpec camera_at(double base_hz, std::uint32_t order, std::uint32_t sensor_id) {
  CameraSpec c;
  c.name = "camera" + std::to_string(sensor_id);
  c.sensor_id = sensor_id;
  c.capture.base_frequency_hz = base_hz;
  c.capture.order = order;
  c.capture.exposure_s = 1e-3;
  c.capture.frame_rate_hz = 30.0;
  return c;
}

Scene one_camera(double base_hz = 20e6, std::uint32_t order = 3) {
  Scene s;
  s.name = "test";
  s.cameras.push_back(camera_at(base_hz, order, 0));
  s.lights.push_back(LightSpec{.name = "light0", .device = 0});
  return s;
}

std::string thrown_message(const std::function<void()>& body) {
  try {
    body();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

TEST(CapturePlan, LowFrequencyZerothMomentThenFourBucketsPerHarmonic) {
  const Scene scene = one_camera(20e6, 3);
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan, 7);
  EXPECT_EQ(plan->plan_id, 7U);
  EXPECT_EQ(plan->header.capture_plan_id, 7U);
  EXPECT_EQ(plan->device_count, 1U);
  EXPECT_EQ(plan->device_ids[0], 0U);
  EXPECT_EQ(plan->frames_per_cycle, 1U);
  ASSERT_EQ(plan->quads_per_frame, 4U + 3U * 4U);
  ASSERT_EQ(plan_quad_count(*plan, 0, 0), 16U);
  for (std::uint32_t q = 0; q < 16; ++q) {
    const auto& quad = plan_quad(*plan, 0, 0, q);
    const std::uint32_t j = q / 4;
    const double f = j == 0 ? 0.9e6 : j * 20e6;
    EXPECT_EQ(quad.frequency_index, j) << q;
    EXPECT_DOUBLE_EQ(quad.light_frequency_hz, f) << q;
    EXPECT_DOUBLE_EQ(quad.sensor_frequency_hz, f) << q;
    EXPECT_NEAR(quad.phase_rad, (q % 4) * std::numbers::pi / 2.0, 1e-15) << q;
    EXPECT_EQ(quad.exposure_slot, q);
    EXPECT_FLOAT_EQ(quad.exposure_s, 1e-3F);
    EXPECT_FLOAT_EQ(quad.amplitude, 1.0F);
    EXPECT_EQ(quad.phase_scheme, static_cast<std::uint32_t>(PhaseScheme::arccos));
    EXPECT_EQ(quad.phase_steps, 8U);
    EXPECT_EQ(quad.stamp_exposure_start_ns, 0U);
  }
  EXPECT_EQ(check_plan(scene, *plan), "");
}

TEST(CapturePlan, UnmodulatedZerothMomentIsLightOnThenLightOff) {
  Scene scene = one_camera(20e6, 2);
  scene.cameras[0].capture.zeroth_moment = ZerothMoment::unmodulated;
  scene.cameras[0].capture.phase_scheme = PhaseScheme::single;
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  ASSERT_EQ(plan_quad_count(*plan, 0, 0), 2U + 8U);
  const auto& on = plan_quad(*plan, 0, 0, 0);
  const auto& off = plan_quad(*plan, 0, 0, 1);
  EXPECT_EQ(on.light_frequency_hz, 0.0);
  EXPECT_EQ(on.sensor_frequency_hz, 0.0);
  EXPECT_EQ(on.amplitude, 1.0F);
  EXPECT_EQ(off.amplitude, 0.0F);
  EXPECT_EQ(on.frequency_index, 0U);
  EXPECT_EQ(off.frequency_index, 0U);
  EXPECT_EQ(on.phase_steps, 1U);
  EXPECT_DOUBLE_EQ(plan_quad(*plan, 0, 0, 2).light_frequency_hz, 20e6);
  EXPECT_DOUBLE_EQ(plan_quad(*plan, 0, 0, 9).light_frequency_hz, 40e6);
  EXPECT_EQ(plan_quad(*plan, 0, 0, 9).phase_steps, 1U);  // single scheme: one phase
  EXPECT_EQ(check_plan(scene, *plan), "");
}

TEST(CapturePlan, EstimatedZerothMomentCapturesNoB0Quads) {
  Scene scene = one_camera(20e6, 4);
  scene.cameras[0].capture.zeroth_moment = ZerothMoment::estimated;
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  ASSERT_EQ(plan_quad_count(*plan, 0, 0), 16U);
  EXPECT_EQ(plan_quad(*plan, 0, 0, 0).frequency_index, 1U);
  EXPECT_DOUBLE_EQ(plan_quad(*plan, 0, 0, 15).light_frequency_hz, 80e6);
  EXPECT_EQ(check_plan(scene, *plan), "");
}

TEST(CapturePlan, HeterodyneQuadsAreOrthogonalWithTheBaseSnappedToWholeCycles) {
  // 20.0004 MHz × 1 ms = 20 000.4 cycles: snapped to 20 MHz (20 000 cycles), sensor f + k/T
  // = 20 MHz + 3 kHz; both integral per exposure (seed 002 Eq. 6).
  Scene scene = one_camera(20.0004e6, 2);
  scene.cameras[0].capture.heterodyne_cycles = 3;
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  ASSERT_EQ(plan_quad_count(*plan, 0, 0), 4U + 8U + 4U);
  for (std::uint32_t q = 4; q < 12; ++q) {
    const auto& quad = plan_quad(*plan, 0, 0, q);
    EXPECT_DOUBLE_EQ(quad.light_frequency_hz, quad.frequency_index * 20e6) << q;
    EXPECT_EQ(quad.light_frequency_hz, quad.sensor_frequency_hz) << q;
  }
  for (std::uint32_t q = 12; q < 16; ++q) {
    const auto& quad = plan_quad(*plan, 0, 0, q);
    EXPECT_EQ(quad.frequency_index, 1U);
    EXPECT_DOUBLE_EQ(quad.light_frequency_hz, 20e6);
    EXPECT_NEAR(quad.sensor_frequency_hz, 20e6 + 3e3, 1e-6);
    const double light_cycles = quad.light_frequency_hz * 1e-3;
    const double sensor_cycles = quad.sensor_frequency_hz * 1e-3;
    EXPECT_NEAR(light_cycles, std::round(light_cycles), 1e-6);
    EXPECT_NEAR(sensor_cycles, std::round(sensor_cycles), 1e-6);
    EXPECT_NEAR(quad.phase_rad, (q % 4) * std::numbers::pi / 2.0, 1e-15);
  }
  EXPECT_EQ(check_plan(scene, *plan), "");
}

TEST(CapturePlan, SlotsAreExposurePlusReadoutAndTheFramePeriodIsOneOverTheRate) {
  Scene scene = one_camera(20e6, 3);
  scene.cameras[0].capture.exposure_s = 0.5e-3;
  scene.cameras[0].capture.frame_rate_hz = 25.0;
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  EXPECT_DOUBLE_EQ(plan->frame_period_s, 1.0 / 25.0);
  EXPECT_DOUBLE_EQ(plan->slot_duration_s, 0.5e-3 + kReadoutGapS);
  std::vector<QuadDrive> drives;
  quad_drives(scene, *plan, 0, 0, 2.0, drives);
  ASSERT_EQ(drives.size(), 16U);
  for (std::size_t q = 0; q < drives.size(); ++q) {
    EXPECT_DOUBLE_EQ(drives[q].start_s, 2.0 + q * (0.5e-3 + kReadoutGapS)) << q;
  }
}

TEST(CapturePlan, AFrameThatDoesNotFitThePeriodThrowsWithTheNumbers) {
  // m = 8 at 1 ms: 36 quads × 1.2 ms = 43.2 ms > 33.3 ms at 30 fps.
  Scene scene = one_camera(8e6, 8);
  scene.cameras[0].limits.light_min_hz = 1e6;
  scene.cameras[0].limits.light_max_hz = 80e6;
  auto plan = std::make_unique<msgs::CapturePlan>();
  const std::string message = thrown_message([&] { make_default_plan(scene, *plan); });
  EXPECT_CONTAINS(message, "36 quads");
  EXPECT_CONTAINS(message, "43.2 ms");
  EXPECT_CONTAINS(message, "33.33 ms");
  scene.cameras[0].capture.frame_rate_hz = 20.0;  // 50 ms: fits
  EXPECT_NO_THROW(make_default_plan(scene, *plan));
}

TEST(CapturePlan, ModulationLimitViolationsThrowNamingTheQuadAndTheValues) {
  // m = 4 at 23 MHz: harmonic 4 is 92 MHz, above the 80 MHz light limit (the OPT8241 default).
  const Scene too_high = one_camera(23e6, 4);
  auto plan = std::make_unique<msgs::CapturePlan>();
  std::string message = thrown_message([&] { make_default_plan(too_high, *plan); });
  EXPECT_CONTAINS(message, "camera 'camera0'");
  EXPECT_CONTAINS(message, "quad 16");
  EXPECT_CONTAINS(message, "9.2e+07");
  EXPECT_CONTAINS(message, "8e+07");
  // 10 MHz harmonic 1 below the 12 MHz lower light limit; the 0.9 MHz b_0 quads are exempt.
  const Scene too_low = one_camera(10e6, 2);
  message = thrown_message([&] { make_default_plan(too_low, *plan); });
  EXPECT_CONTAINS(message, "quad 4 (frequency_index 1)");
  EXPECT_CONTAINS(message, "below the light limit 1.2e+07");
  // The sensor limit: heterodyne sensor above 95 MHz while the light is at its 80 MHz maximum is
  // covered by the same check; here the sensor limit is lowered under the light frequency.
  Scene sensor_limited = one_camera(20e6, 1);
  sensor_limited.cameras[0].limits.sensor_max_hz = 15e6;
  message = thrown_message([&] { make_default_plan(sensor_limited, *plan); });
  EXPECT_CONTAINS(message, "sensor_frequency_hz 2e+07 Hz above the sensor limit 1.5e+07");
  // More than Limits.MAX_QUADS quads.
  Scene too_many = one_camera(2e6, 8);
  too_many.cameras[0].limits.light_min_hz = 1e6;
  too_many.cameras[0].capture.heterodyne_cycles = 1;
  too_many.cameras[0].capture.frame_rate_hz = 1.0;
  message = thrown_message([&] { make_default_plan(too_many, *plan); });
  EXPECT_CONTAINS(message, "40 quads");
  EXPECT_CONTAINS(message, "MAX_QUADS = 36");
}

/// Two cameras in one room at different frequencies, camera 1 with fewer quads; a constant lamp.
Scene shared_room() {
  Scene s;
  s.name = "shared";
  s.cameras.push_back(camera_at(20e6, 3, 0));
  s.cameras.push_back(camera_at(25e6, 2, 5));
  s.cameras[1].sensor.clock_offset_ppm = 1.5;
  s.lights.push_back(LightSpec{.name = "light0", .device = 0});
  s.lights.push_back(LightSpec{.name = "light1", .device = 1});
  s.lights.push_back(LightSpec{.name = "lamp", .device = -1});
  return s;
}

TEST(CapturePlan, SharedSlotsDriveEachLightByItsOwnDevicesQuad) {
  const Scene scene = shared_room();
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  ASSERT_EQ(plan->device_count, 2U);
  EXPECT_EQ(plan->device_ids[0], 0U);
  EXPECT_EQ(plan->device_ids[1], 5U);
  EXPECT_EQ(plan->quads_per_frame, 16U);
  EXPECT_EQ(plan_quad_count(*plan, 0, 0), 16U);
  EXPECT_EQ(plan_quad_count(*plan, 1, 0), 12U);  // padded with exposure 0
  EXPECT_EQ(plan_quad(*plan, 1, 0, 12).exposure_s, 0.0F);
  EXPECT_EQ(check_plan(scene, *plan), "");

  std::vector<QuadDrive> drives0;
  std::vector<QuadDrive> drives1;
  quad_drives(scene, *plan, 0, 0, 0.0, drives0);
  quad_drives(scene, *plan, 1, 0, 0.0, drives1);
  ASSERT_EQ(drives0.size(), 16U);
  ASSERT_EQ(drives1.size(), 12U);
  for (std::uint32_t q = 0; q < 16; ++q) {
    const QuadDrive& d = drives0[q];
    EXPECT_DOUBLE_EQ(d.sensor.sensor_frequency_hz, plan_quad(*plan, 0, 0, q).sensor_frequency_hz);
    EXPECT_TRUE(d.lights[0].on);
    EXPECT_DOUBLE_EQ(d.lights[0].frequency_hz, plan_quad(*plan, 0, 0, q).light_frequency_hz);
    EXPECT_EQ(d.lights[0].clock_offset_ppm, 0.0);
    if (q < 12) {
      EXPECT_TRUE(d.lights[1].on) << q;
      EXPECT_DOUBLE_EQ(d.lights[1].frequency_hz, plan_quad(*plan, 1, 0, q).light_frequency_hz);
      EXPECT_EQ(d.lights[1].clock_offset_ppm, 1.5);
    } else {
      EXPECT_FALSE(d.lights[1].on) << "camera 1 has no quad in slot " << q;
    }
    EXPECT_TRUE(d.lights[2].on);  // the lamp: constant, always
    EXPECT_EQ(d.lights[2].frequency_hz, 0.0);
    EXPECT_FALSE(d.lights[3].on);  // no such light
  }
  // Slot 5: camera 0 measures harmonic 1 at 20 MHz, camera 1 at 25 MHz; each sees both lights.
  EXPECT_DOUBLE_EQ(drives1[5].sensor.sensor_frequency_hz, 25e6);
  EXPECT_DOUBLE_EQ(drives1[5].lights[0].frequency_hz, 20e6);
  EXPECT_DOUBLE_EQ(drives1[5].lights[1].frequency_hz, 25e6);
  // Same frames, same slot: the start times agree across cameras.
  EXPECT_DOUBLE_EQ(drives0[5].start_s, drives1[5].start_s);
}

TEST(CapturePlan, ALightOffQuadTurnsItsDevicesLightOff) {
  Scene scene = shared_room();
  scene.cameras[1].capture.zeroth_moment = ZerothMoment::unmodulated;
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  std::vector<QuadDrive> drives0;
  quad_drives(scene, *plan, 0, 0, 0.0, drives0);
  EXPECT_TRUE(drives0[0].lights[1].on);  // camera 1 slot 0: light constant
  EXPECT_EQ(drives0[0].lights[1].frequency_hz, 0.0);
  EXPECT_FALSE(drives0[1].lights[1].on);  // camera 1 slot 1: light off
}

TEST(CapturePlan, CheckPlanRejectsWrongDevicesAndOverLimitFrequencies) {
  const Scene scene = shared_room();
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  ASSERT_EQ(check_plan(scene, *plan), "");

  auto wrong = std::make_unique<msgs::CapturePlan>(*plan);
  wrong->device_count = 1;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "device_count 1 but the scene 'shared' has 2 cameras");
  wrong->device_count = 5;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "device_count 5 must be in [1, 4]");

  *wrong = *plan;
  wrong->device_ids[1] = 9;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "no sensor id 5");

  *wrong = *plan;
  plan_quad(*wrong, 0, 0, 6).light_frequency_hz = 90e6;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "quads[device 0 ('camera0'), frame 0, quad 6]");
  EXPECT_CONTAINS(check_plan(scene, *wrong), "9e+07 Hz above the light limit 8e+07");

  *wrong = *plan;
  plan_quad(*wrong, 1, 0, 2).sensor_frequency_hz = 100e6;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "sensor_frequency_hz 1e+08 Hz above the sensor limit");

  *wrong = *plan;
  plan_quad(*wrong, 0, 0, 15).exposure_slot = 40;  // 41 × 1.2 ms > 33 ms
  EXPECT_CONTAINS(check_plan(scene, *wrong), "exposure_slot 40");

  *wrong = *plan;
  wrong->frames_per_cycle = 0;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "frames_per_cycle 0");

  *wrong = *plan;
  plan_quad(*wrong, 0, 0, 3).amplitude = 1.5F;
  EXPECT_CONTAINS(check_plan(scene, *wrong), "amplitude 1.5");

  *wrong = *plan;
  plan_quad(*wrong, 0, 0, 3).phase_rad = std::nan("");
  EXPECT_CONTAINS(check_plan(scene, *wrong), "phase_rad nan");
}

TEST(CapturePlan, QuadDrivesOfAMultiFrameCycleUseTheFrameModuloTheCycle) {
  const Scene scene = one_camera(20e6, 1);
  auto plan = std::make_unique<msgs::CapturePlan>();
  make_default_plan(scene, *plan);
  plan->frames_per_cycle = 2;
  for (std::uint32_t q = 0; q < plan->quads_per_frame; ++q) {
    plan_quad(*plan, 0, 1, q) = plan_quad(*plan, 0, 0, q);
    if (plan_quad(*plan, 0, 1, q).frequency_index == 1) {
      plan_quad(*plan, 0, 1, q).light_frequency_hz = 30e6;
      plan_quad(*plan, 0, 1, q).sensor_frequency_hz = 30e6;
    }
  }
  ASSERT_EQ(check_plan(scene, *plan), "");
  std::vector<QuadDrive> drives;
  quad_drives(scene, *plan, 0, 3, 0.1, drives);  // frame 3 of the loop = cycle frame 1
  ASSERT_EQ(drives.size(), 8U);
  EXPECT_DOUBLE_EQ(drives[5].sensor.sensor_frequency_hz, 30e6);
  EXPECT_DOUBLE_EQ(drives[5].lights[0].frequency_hz, 30e6);
  quad_drives(scene, *plan, 0, 4, 0.1, drives);
  EXPECT_DOUBLE_EQ(drives[5].sensor.sensor_frequency_hz, 20e6);
}

}  // namespace
}  // namespace tofpipe::sim
