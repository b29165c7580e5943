// Default capture plans, plan checks and per-quad light drives (capture_plan.hpp).
#include "tofpipe/sim/capture_plan.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "format_text.hpp"

#include "tofpipe/core/doppler.hpp"
#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::sim {
namespace {

using msgs::Limits;
using msgs::QuadSettings;

constexpr double kHalfPi = std::numbers::pi / 2.0;

std::uint32_t steps_of(const CaptureSpec& capture) {
  return capture.phase_scheme == PhaseScheme::single ? 1U : capture.phase_steps;
}

/// One quad of the default plan (stamp 0: a plan has no times yet).
QuadSettings make_quad(double light_hz, double sensor_hz, double phase_rad, float amplitude,
                       const CaptureSpec& capture, std::uint32_t frequency_index,
                       PhaseScheme scheme, std::uint32_t steps) {
  QuadSettings q{};
  q.light_frequency_hz = light_hz;
  q.sensor_frequency_hz = sensor_hz;
  q.phase_rad = phase_rad;
  q.amplitude = amplitude;
  q.exposure_s = static_cast<float>(capture.exposure_s);
  q.stamp_exposure_start_ns = 0;
  q.exposure_slot = 0;  // set by the caller from the position in the frame
  q.frequency_index = frequency_index;
  q.phase_scheme = static_cast<std::uint32_t>(scheme);
  q.phase_steps = steps;
  return q;
}

void append_four_buckets(std::vector<QuadSettings>& quads, double light_hz, double sensor_hz,
                         const CaptureSpec& capture, std::uint32_t frequency_index) {
  // ψ = 0, 90°, 180°, 270° (seed 002 Eqs. 1–5; core/baselines.hpp four_bucket_to_moment order).
  for (int k = 0; k < 4; ++k) {
    quads.push_back(make_quad(light_hz, sensor_hz, k * kHalfPi, 1.0F, capture, frequency_index,
                              capture.phase_scheme, steps_of(capture)));
  }
}

/// Why a quad breaks the camera's limits, or "" (b_0 quads, frequency_index 0, are exempt from
/// the lower light limit: seed 000 Sec. 6 measures b_0 at 900 kHz).
std::string limit_violation(const QuadSettings& q, const ModulationLimits& limits) {
  const bool modulated = q.light_frequency_hz != 0.0;
  if (!std::isfinite(q.light_frequency_hz) || q.light_frequency_hz < 0.0) {
    return detail::format_text("light_frequency_hz {} is not a frequency", q.light_frequency_hz);
  }
  if (!std::isfinite(q.sensor_frequency_hz) || q.sensor_frequency_hz < 0.0) {
    return detail::format_text("sensor_frequency_hz {} is not a frequency", q.sensor_frequency_hz);
  }
  if (modulated && q.light_frequency_hz > limits.light_max_hz) {
    return detail::format_text("light_frequency_hz {:.6g} Hz above the light limit {:.6g} Hz",
                               q.light_frequency_hz, limits.light_max_hz);
  }
  if (modulated && q.frequency_index != 0 && q.light_frequency_hz < limits.light_min_hz) {
    return detail::format_text("light_frequency_hz {:.6g} Hz below the light limit {:.6g} Hz",
                               q.light_frequency_hz, limits.light_min_hz);
  }
  if (q.sensor_frequency_hz > limits.sensor_max_hz) {
    return detail::format_text("sensor_frequency_hz {:.6g} Hz above the sensor limit {:.6g} Hz",
                               q.sensor_frequency_hz, limits.sensor_max_hz);
  }
  return {};
}

/// The light drive a device's quad gives its lights during that exposure.
LightDrive drive_from(const QuadSettings& q, double clock_offset_ppm) {
  LightDrive d{};
  d.on = q.exposure_s > 0.0F && q.amplitude > 0.0F;
  d.frequency_hz = d.on ? q.light_frequency_hz : 0.0;
  d.phase_rad = 0.0;  // lights run at phase 0 of their device's reference; ψ is the gate's
  d.amplitude = d.on ? q.amplitude : 0.0F;
  d.clock_offset_ppm = clock_offset_ppm;
  return d;
}

/// The plan device index of each scene camera (-1 when absent).
int device_of_camera(const Scene& scene, const msgs::CapturePlan& plan, std::size_t camera) {
  if (camera >= scene.cameras.size()) return -1;
  return plan_device_index(plan, scene.cameras[camera].sensor_id);
}

}  // namespace

int plan_device_index(const msgs::CapturePlan& plan, std::uint32_t sensor_id) noexcept {
  const std::uint32_t count = std::min<std::uint32_t>(plan.device_count, Limits::MAX_DEVICES);
  for (std::uint32_t d = 0; d < count; ++d) {
    if (plan.device_ids[d] == sensor_id) return static_cast<int>(d);
  }
  return -1;
}

const QuadSettings& plan_quad(const msgs::CapturePlan& plan, std::uint32_t device,
                              std::uint32_t frame, std::uint32_t quad) noexcept {
  return plan.quads[(static_cast<std::size_t>(device) * Limits::MAX_FRAMES_PER_PLAN + frame) *
                        Limits::MAX_QUADS +
                    quad];
}
QuadSettings& plan_quad(msgs::CapturePlan& plan, std::uint32_t device, std::uint32_t frame,
                        std::uint32_t quad) noexcept {
  return plan.quads[(static_cast<std::size_t>(device) * Limits::MAX_FRAMES_PER_PLAN + frame) *
                        Limits::MAX_QUADS +
                    quad];
}

std::uint32_t plan_quad_count(const msgs::CapturePlan& plan, std::uint32_t device,
                              std::uint32_t frame) noexcept {
  const std::uint32_t limit = std::min<std::uint32_t>(plan.quads_per_frame, Limits::MAX_QUADS);
  std::uint32_t n = 0;
  while (n < limit && plan_quad(plan, device, frame, n).exposure_s > 0.0F) ++n;
  return n;
}

std::vector<QuadSettings> default_quads(const CameraSpec& camera) {
  const CaptureSpec& capture = camera.capture;
  const std::string who = detail::format_text("camera '{}'", camera.name);
  if (!(capture.exposure_s > 0.0) || !std::isfinite(capture.exposure_s)) {
    throw std::invalid_argument(
        detail::format_text("{}: capture.exposure_s {} must be > 0", who, capture.exposure_s));
  }
  if (!(capture.base_frequency_hz > 0.0) || !std::isfinite(capture.base_frequency_hz)) {
    throw std::invalid_argument(detail::format_text("{}: capture.base_frequency_hz {} must be > 0",
                                                    who, capture.base_frequency_hz));
  }
  if (capture.phase_scheme != PhaseScheme::single && capture.phase_steps == 0) {
    throw std::invalid_argument(detail::format_text("{}: capture.phase_steps 0 must be >= 1", who));
  }
  // Orthogonal heterodyne needs f·T integral (seed 002 Eq. 6): snap f for every quad of this
  // camera so that the homodyne quads the velocity is a ratio against run at the same f.
  double f = capture.base_frequency_hz;
  if (capture.heterodyne_cycles != 0) {
    f = core::nearest_orthogonal_frequency(capture.exposure_s, f);
  }

  std::vector<QuadSettings> quads;
  switch (capture.zeroth_moment) {
    case ZerothMoment::low_frequency:
      if (!(capture.zeroth_frequency_hz > 0.0)) {
        throw std::invalid_argument(detail::format_text(
            "{}: capture.zeroth_frequency_hz {} must be > 0", who, capture.zeroth_frequency_hz));
      }
      append_four_buckets(quads, capture.zeroth_frequency_hz, capture.zeroth_frequency_hz, capture,
                          0);
      break;
    case ZerothMoment::unmodulated:
      // Light constant, then light off: b_0 = their difference (the gate is constant too).
      quads.push_back(make_quad(0.0, 0.0, 0.0, 1.0F, capture, 0, PhaseScheme::single, 1));
      quads.push_back(make_quad(0.0, 0.0, 0.0, 0.0F, capture, 0, PhaseScheme::single, 1));
      break;
    case ZerothMoment::estimated:
      break;
  }
  for (std::uint32_t j = 1; j <= capture.order; ++j) {
    append_four_buckets(quads, j * f, j * f, capture, j);
  }
  if (capture.heterodyne_cycles != 0) {
    const double sensor_hz =
        core::orthogonal_partner_frequency(f, capture.exposure_s, capture.heterodyne_cycles);
    append_four_buckets(quads, f, sensor_hz, capture, 1);
  }
  if (quads.empty()) {
    throw std::invalid_argument(detail::format_text(
        "{}: capture.order 0 with zeroth_moment estimated captures nothing", who));
  }
  if (quads.size() > Limits::MAX_QUADS) {
    throw std::invalid_argument(detail::format_text(
        "{}: {} quads per frame (order {}, zeroth moment and heterodyne quads) exceed "
        "Limits.MAX_QUADS = {}",
        who, quads.size(), capture.order, Limits::MAX_QUADS));
  }
  for (std::size_t q = 0; q < quads.size(); ++q) {
    quads[q].exposure_slot = static_cast<std::uint32_t>(q);
    const std::string why = limit_violation(quads[q], camera.limits);
    if (!why.empty()) {
      throw std::invalid_argument(detail::format_text("{}: quad {} (frequency_index {}): {}", who,
                                                      q, quads[q].frequency_index, why));
    }
  }
  return quads;
}

void make_default_plan(const Scene& scene, msgs::CapturePlan& plan, std::uint32_t plan_id) {
  if (scene.cameras.empty()) throw std::invalid_argument("scene has no cameras: nothing to plan");
  if (scene.cameras.size() > Limits::MAX_DEVICES) {
    throw std::invalid_argument(
        detail::format_text("scene has {} cameras; a plan holds Limits.MAX_DEVICES = {}",
                            scene.cameras.size(), Limits::MAX_DEVICES));
  }
  std::vector<std::vector<QuadSettings>> per_camera;
  double period_s = 0.0;
  double longest_exposure_s = 0.0;
  std::size_t most_quads = 0;
  for (const CameraSpec& camera : scene.cameras) {
    if (!(camera.capture.frame_rate_hz > 0.0) || !std::isfinite(camera.capture.frame_rate_hz)) {
      throw std::invalid_argument(
          detail::format_text("camera '{}': capture.frame_rate_hz {} must be > 0", camera.name,
                              camera.capture.frame_rate_hz));
    }
    per_camera.push_back(default_quads(camera));
    period_s = std::max(period_s, 1.0 / camera.capture.frame_rate_hz);
    longest_exposure_s = std::max(longest_exposure_s, camera.capture.exposure_s);
    most_quads = std::max(most_quads, per_camera.back().size());
  }
  const double slot_s = longest_exposure_s + kReadoutGapS;
  const double busy_s = static_cast<double>(most_quads) * slot_s;
  if (busy_s > period_s * (1.0 + 1e-9)) {
    throw std::invalid_argument(detail::format_text(
        "scene '{}': {} quads × ({:.4g} ms exposure + {:.4g} ms readout) = {:.4g} ms do not fit "
        "in the frame period {:.4g} ms (frame_rate_hz {:.4g}); lower the order, the exposure or "
        "the frame rate",
        scene.name, most_quads, longest_exposure_s * 1e3, kReadoutGapS * 1e3, busy_s * 1e3,
        period_s * 1e3, 1.0 / period_s));
  }
  plan = msgs::CapturePlan{};
  plan.header.sequence = 0;
  plan.header.capture_plan_id = plan_id;
  plan.plan_id = plan_id;
  plan.device_count = static_cast<std::uint32_t>(scene.cameras.size());
  plan.frames_per_cycle = 1;
  plan.quads_per_frame = static_cast<std::uint32_t>(most_quads);
  plan.frame_period_s = period_s;
  plan.slot_duration_s = slot_s;
  for (std::uint32_t d = 0; d < plan.device_count; ++d) {
    plan.device_ids[d] = scene.cameras[d].sensor_id;
    for (std::size_t q = 0; q < per_camera[d].size(); ++q) {
      plan_quad(plan, d, 0, static_cast<std::uint32_t>(q)) = per_camera[d][q];
    }
  }
}

std::string check_plan(const Scene& scene, const msgs::CapturePlan& plan) {
  if (plan.device_count == 0 || plan.device_count > Limits::MAX_DEVICES) {
    return detail::format_text("device_count {} must be in [1, {}]", plan.device_count,
                               Limits::MAX_DEVICES);
  }
  if (plan.device_count != scene.cameras.size()) {
    return detail::format_text("device_count {} but the scene '{}' has {} cameras",
                               plan.device_count, scene.name, scene.cameras.size());
  }
  for (std::uint32_t d = 0; d < plan.device_count; ++d) {
    for (std::uint32_t e = d + 1; e < plan.device_count; ++e) {
      if (plan.device_ids[d] == plan.device_ids[e]) {
        return detail::format_text("device_ids[{}] = device_ids[{}] = {}: duplicate sensor id", d,
                                   e, plan.device_ids[d]);
      }
    }
  }
  for (const CameraSpec& camera : scene.cameras) {
    if (plan_device_index(plan, camera.sensor_id) < 0) {
      return detail::format_text("device_ids has no sensor id {} (camera '{}')", camera.sensor_id,
                                 camera.name);
    }
  }
  if (plan.frames_per_cycle == 0 || plan.frames_per_cycle > Limits::MAX_FRAMES_PER_PLAN) {
    return detail::format_text("frames_per_cycle {} must be in [1, {}]", plan.frames_per_cycle,
                               Limits::MAX_FRAMES_PER_PLAN);
  }
  if (plan.quads_per_frame == 0 || plan.quads_per_frame > Limits::MAX_QUADS) {
    return detail::format_text("quads_per_frame {} must be in [1, {}]", plan.quads_per_frame,
                               Limits::MAX_QUADS);
  }
  if (!(plan.frame_period_s > 0.0) || !std::isfinite(plan.frame_period_s)) {
    return detail::format_text("frame_period_s {} must be > 0", plan.frame_period_s);
  }
  if (!(plan.slot_duration_s > 0.0) || !std::isfinite(plan.slot_duration_s)) {
    return detail::format_text("slot_duration_s {} must be > 0", plan.slot_duration_s);
  }
  for (std::uint32_t d = 0; d < plan.device_count; ++d) {
    const int camera_index = [&] {
      for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
        if (scene.cameras[c].sensor_id == plan.device_ids[d]) return static_cast<int>(c);
      }
      return -1;
    }();
    const CameraSpec& camera = scene.cameras[static_cast<std::size_t>(camera_index)];
    for (std::uint32_t f = 0; f < plan.frames_per_cycle; ++f) {
      const std::uint32_t count = plan_quad_count(plan, d, f);
      if (count == 0) {
        return detail::format_text("device {} (camera '{}') frame {}: no quad with exposure_s > 0",
                                   d, camera.name, f);
      }
      for (std::uint32_t q = 0; q < plan.quads_per_frame; ++q) {
        const QuadSettings& quad = plan_quad(plan, d, f, q);
        const std::string where =
            detail::format_text("quads[device {} ('{}'), frame {}, quad {}]", d, camera.name, f, q);
        if (q >= count) {
          if (quad.exposure_s != 0.0F) {
            return detail::format_text("{}.exposure_s {} after a padding quad (exposure 0)", where,
                                       quad.exposure_s);
          }
          continue;
        }
        if (!std::isfinite(quad.exposure_s)) {
          return detail::format_text("{}.exposure_s {} is not finite", where, quad.exposure_s);
        }
        if (quad.exposure_s > plan.slot_duration_s) {
          return detail::format_text("{}.exposure_s {} s is longer than slot_duration_s {} s",
                                     where, quad.exposure_s, plan.slot_duration_s);
        }
        if (static_cast<double>(quad.exposure_slot + 1) * plan.slot_duration_s >
            plan.frame_period_s * (1.0 + 1e-9)) {
          return detail::format_text(
              "{}.exposure_slot {} ends at {} s, after the frame period {} s", where,
              quad.exposure_slot, (quad.exposure_slot + 1) * plan.slot_duration_s,
              plan.frame_period_s);
        }
        if (!(quad.amplitude >= 0.0F && quad.amplitude <= 1.0F)) {
          return detail::format_text("{}.amplitude {} must be in [0, 1]", where, quad.amplitude);
        }
        if (!std::isfinite(quad.phase_rad)) {
          return detail::format_text("{}.phase_rad {} is not finite", where, quad.phase_rad);
        }
        if (quad.phase_scheme > static_cast<std::uint32_t>(PhaseScheme::arccos)) {
          return detail::format_text("{}.phase_scheme {} is not 0, 1 or 2", where,
                                     quad.phase_scheme);
        }
        if (quad.phase_steps == 0)
          return detail::format_text("{}.phase_steps 0 must be >= 1", where);
        if (quad.frequency_index > Limits::MAX_ORDER) {
          return detail::format_text("{}.frequency_index {} above Limits.MAX_ORDER {}", where,
                                     quad.frequency_index, Limits::MAX_ORDER);
        }
        const std::string why = limit_violation(quad, camera.limits);
        if (!why.empty()) return where + ": " + why;
      }
    }
  }
  return {};
}

void quad_drives(const Scene& scene, const msgs::CapturePlan& plan, std::uint32_t camera,
                 std::uint32_t frame, double frame_start_s, std::vector<QuadDrive>& out) {
  const int device = device_of_camera(scene, plan, camera);
  if (device < 0) {
    throw std::invalid_argument(
        detail::format_text("quad_drives: camera {} is not in the plan", camera));
  }
  if (scene.lights.size() > kMaxLights) {
    throw std::invalid_argument(detail::format_text(
        "scene has {} lights; the sensor model takes {}", scene.lights.size(), kMaxLights));
  }
  const std::uint32_t cycle_frame = frame % std::max<std::uint32_t>(plan.frames_per_cycle, 1);
  const auto own = static_cast<std::uint32_t>(device);
  const std::uint32_t count = plan_quad_count(plan, own, cycle_frame);
  out.resize(count);  // no allocation once sized (the per-frame call of moving scenes)
  for (std::uint32_t q = 0; q < count; ++q) {
    QuadDrive& drive = out[q];
    drive.sensor = plan_quad(plan, own, cycle_frame, q);
    drive.start_s = frame_start_s + drive.sensor.exposure_slot * plan.slot_duration_s;
    drive.lights = {};
    for (std::size_t l = 0; l < scene.lights.size(); ++l) {
      const LightSpec& light = scene.lights[l];
      LightDrive& ld = drive.lights[l];
      if (light.device < 0) {
        // An unmodulated lamp: always on, constant (adds to the ambient of every quad).
        ld = LightDrive{.on = true,
                        .frequency_hz = 0.0,
                        .phase_rad = 0.0,
                        .amplitude = 1.0F,
                        .clock_offset_ppm = 0.0};
        continue;
      }
      const auto light_camera = static_cast<std::size_t>(light.device);
      const int light_device = device_of_camera(scene, plan, light_camera);
      if (light_device < 0) continue;  // its camera is not in the plan: dark
      const double ppm = scene.cameras[light_camera].sensor.clock_offset_ppm;
      const auto ld_index = static_cast<std::uint32_t>(light_device);
      const std::uint32_t its_count = plan_quad_count(plan, ld_index, cycle_frame);
      for (std::uint32_t k = 0; k < its_count; ++k) {
        const QuadSettings& its = plan_quad(plan, ld_index, cycle_frame, k);
        if (its.exposure_slot == drive.sensor.exposure_slot) {
          ld = drive_from(its, ppm);
          break;
        }
      }
    }
  }
}

}  // namespace tofpipe::sim
