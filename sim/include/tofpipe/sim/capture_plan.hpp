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
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tofpipe/msgs/capture_plan.hpp"
#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/sensor_model.hpp"

namespace tofpipe::sim {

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
