// Capture plans from a scene: what each camera captures per frame when no CapturePlan topic
// overrides it (msgs/CapturePlan.msg), and the per-quad drives the sensor model needs.
//
// Default quad order of one frame of camera c (CaptureSpec):
//   zeroth moment: low_frequency → 4 quads (ψ = 0, 90°, 180°, 270°) at zeroth_frequency_hz,
//                  unmodulated → 2 quads (light constant, light off), estimated → none;
//   harmonics j = 1..m: 4 quads each at j·f (frequency_index = j), ψ = 0, 90°, 180°, 270°;
//   heterodyne (heterodyne_cycles = k ≠ 0): 4 quads, light f, sensor f + k/T (Eq. 6).
// Every quad gets its own exposure slot, slot_duration = exposure + readout gap; cameras share
// slots (they expose at the same time) unless a scheduler says otherwise — that is what makes
// same-frequency cameras interfere (seed 002 Fig. 6).
//
// Conventions of the plans made here (check_plan accepts any plan that follows them):
//   * cameras of one plan share one frame period, the slowest camera's 1/frame_rate_hz, and one
//     slot length, the longest exposure + kReadoutGapS; all slots of a frame must fit in the
//     period;
//   * a device with fewer quads than quads_per_frame pads its trailing entries with
//     exposure_s = 0 ("no quad"); its RawFrame carries only the leading quads;
//   * an unmodulated quad has light_frequency_hz = sensor_frequency_hz = 0; "light off" is
//     amplitude 0;
//   * heterodyne (k ≠ 0): the base frequency f of all the camera's quads is snapped to an integer
//     number of cycles per exposure, round(f·T)/T (core/doppler.hpp nearest_orthogonal_frequency),
//     so that f·T and (f + k/T)·T are integers (seed 002 Eq. 6); heterodyne quads are
//     frequency_index 1 with sensor ≠ light.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tofpipe/msgs/capture_plan.hpp"
#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/sensor_model.hpp"

namespace tofpipe::sim {

/// Dead time after each exposure before the next slot starts (sensor readout) [s].
inline constexpr double kReadoutGapS = 0.2e-3;

/// The default quads of one camera's frame in order (exposure_slot = position in the frame).
/// Throws std::invalid_argument naming the camera, the quad and the value if a frequency breaks
/// the camera's ModulationLimits or the count exceeds Limits.MAX_QUADS.
std::vector<msgs::QuadSettings> default_quads(const CameraSpec& camera);

/// Index of the device with sensor id `sensor_id` in plan.device_ids, or -1.
int plan_device_index(const msgs::CapturePlan& plan, std::uint32_t sensor_id) noexcept;

/// Number of quads device `device` has in frame `frame` (leading quads with exposure_s > 0).
std::uint32_t plan_quad_count(const msgs::CapturePlan& plan, std::uint32_t device,
                              std::uint32_t frame) noexcept;

/// Entry (device, frame, quad) of the plan (msgs/CapturePlan.msg layout).
const msgs::QuadSettings& plan_quad(const msgs::CapturePlan& plan, std::uint32_t device,
                                    std::uint32_t frame, std::uint32_t quad) noexcept;
msgs::QuadSettings& plan_quad(msgs::CapturePlan& plan, std::uint32_t device, std::uint32_t frame,
                              std::uint32_t quad) noexcept;

/// The scene's default plan for all cameras (device d = camera d, 1 frame per cycle). Throws
/// std::invalid_argument if a camera's capture breaks its modulation limits or Limits.MAX_QUADS.
void make_default_plan(const Scene& scene, msgs::CapturePlan& plan, std::uint32_t plan_id = 1);

/// Checks a plan received on the topic against the scene (device count, limits, quad counts);
/// returns an empty string if usable, else what is wrong (field and value).
std::string check_plan(const Scene& scene, const msgs::CapturePlan& plan);

/// The drives of camera `camera`'s quads in frame `frame` of the plan, for the frame starting at
/// scene time frame_start_s [s]: each light's settings come from its device's quad in the same
/// exposure slot (off if that device has no quad there). Fills `out` (resized; setup-time use).
void quad_drives(const Scene& scene, const msgs::CapturePlan& plan, std::uint32_t camera,
                 std::uint32_t frame, double frame_start_s, std::vector<QuadDrive>& out);

}  // namespace tofpipe::sim
