# Shared room, 4 cameras — issue 4 §4 "two cameras in one room, and four"; seed 002 Sec. 5,
# Eqs. 9–10, Fig. 6: cameras with their own colocated lights at the same frequency interfere (the
# other camera's light beats with this sensor at the frequency difference); different frequencies
# do not. All cameras use the same nominal base frequency here (20 MHz, m = 4: 20..80 MHz,
# the OPT8241 light's range of seed 002 Sec. 4; Fig. 6 sweeps 20–30 MHz) — the scheduler (a later
# issue) assigns different ones — and small oscillator errors (clock_offset_ppm) make the
# same-frequency pairs beat slowly:
#   tof0–tof1 0.8 ppm → 16.0 Hz
#   tof0–tof2 0.3 ppm → 6.0 Hz
#   tof0–tof3 1.1 ppm → 22.0 Hz
#   tof1–tof2 0.5 ppm → 10.0 Hz
#   tof1–tof3 0.3 ppm → 6.0 Hz
#   tof2–tof3 0.8 ppm → 16.0 Hz
# (beat at f·Δppm; at the 4th harmonic 4×). The cameras expose in the same slots by default
# (capture_plan.hpp), which is what makes them interfere.
#
# Room (world: x along the room, y across, z up): 6 m × 4 m × 2.5 m, walls/floor/ceiling as
# inward-facing rectangles, a table (box 1.2 × 0.8 × 0.75 m) with a ball on it, a crate and a
# cabinet, all ≥ 1.9 m from every camera. Cameras at 1.2 m height in the room's corners, looking
# diagonally across and slightly down.
# Exposure (1 ms, ≈ 1e4·w e mean per quad from one light, peak 2e4·w, full well 20000 e), power 8:
# floor at the bottom image row (≈ 2.1 m, cos θ_i ≈ 0.57) w = 8·0.8/π·0.57/4.4 = 0.27 → 2700 e;
# table/crate/cabinet at 1.9–3 m w ≈ 0.2–0.55; far wall (≈ 5.7 m) w ≈ 0.06 → 600 e. The other
# cameras' lights add their mean. The beams are 45° cones (the illuminator matches the camera's
# 74° × 59° view, half-diagonal 43°): with hemispherical beams (90°) a light lights the side
# wall 0.5 m beside it and another camera saw that spot saturate (0.2–0.5 % of pixel·quads).
# Exposure measured (Simulator, frames 0–1, 1 bounce ≤ 64 samples): p50 2100–2500 e, p99 5800–11300 e,
# max 13600 e per quad, nothing saturated.
name: shared_room_4
description: 4 cameras with colocated lights in one furnished room, same nominal base frequency, beating clocks.
cameras:
  - name: tof0
    sensor_id: 0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [0.3, -1.5, 1.2], look_at: [4.0, 0.5, 0.8], up: [0, 0, 1]}
    sensor: {clock_offset_ppm: 0.5}
    capture:
      base_frequency_hz: 20.0e6
      order: 4
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
  - name: tof1
    sensor_id: 1
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [0.3, 1.5, 1.2], look_at: [4.0, -0.5, 0.8], up: [0, 0, 1]}
    sensor: {clock_offset_ppm: -0.3}
    capture:
      base_frequency_hz: 20.0e6
      order: 4
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
  - name: tof2
    sensor_id: 2
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [5.7, -1.5, 1.2], look_at: [2.0, 0.5, 0.8], up: [0, 0, 1]}
    sensor: {clock_offset_ppm: 0.2}
    capture:
      base_frequency_hz: 20.0e6
      order: 4
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
  - name: tof3
    sensor_id: 3
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [5.7, 1.5, 1.2], look_at: [2.0, -0.5, 0.8], up: [0, 0, 1]}
    sensor: {clock_offset_ppm: -0.6}
    capture:
      base_frequency_hz: 20.0e6
      order: 4
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
lights:
  - {name: laser0, device: tof0, colocated: true, power: 8, beam_half_angle_deg: 45}
  - {name: laser1, device: tof1, colocated: true, power: 8, beam_half_angle_deg: 45}
  - {name: laser2, device: tof2, colocated: true, power: 8, beam_half_angle_deg: 45}
  - {name: laser3, device: tof3, colocated: true, power: 8, beam_half_angle_deg: 45}
materials:
  - {name: plaster, kind: lambertian, albedo: 0.7}
  - {name: floor, kind: lambertian, albedo: 0.4}
  - {name: wood, kind: lambertian, albedo: 0.5}
  - {name: white, kind: lambertian, albedo: 0.85}
objects:
  - {name: floor, shape: rectangle, material: floor, size: [6, 4], pose: {position: [3, 0, 0], normal: [0, 0, 1], up: [0, 1, 0]}}
  - {name: ceiling, shape: rectangle, material: plaster, size: [6, 4], pose: {position: [3, 0, 2.5], normal: [0, 0, -1], up: [0, 1, 0]}}
  - {name: wall_x0, shape: rectangle, material: plaster, size: [4, 2.5], pose: {position: [0, 0, 1.25], normal: [1, 0, 0], up: [0, 0, 1]}}
  - {name: wall_x6, shape: rectangle, material: plaster, size: [4, 2.5], pose: {position: [6, 0, 1.25], normal: [-1, 0, 0], up: [0, 0, 1]}}
  - {name: wall_y-2, shape: rectangle, material: plaster, size: [6, 2.5], pose: {position: [3, -2, 1.25], normal: [0, 1, 0], up: [0, 0, 1]}}
  - {name: wall_y+2, shape: rectangle, material: plaster, size: [6, 2.5], pose: {position: [3, 2, 1.25], normal: [0, -1, 0], up: [0, 0, 1]}}
  - {name: table, shape: box, material: wood, size: [1.2, 0.8, 0.75], pose: {position: [3, 0, 0.375]}}
  - {name: ball, shape: sphere, material: white, radius: 0.1, pose: {position: [3.2, 0.1, 0.85]}}
  - {name: crate, shape: box, material: wood, size: [0.6, 0.6, 0.6], pose: {position: [2.5, -0.6, 0.3]}}
  - {name: cabinet, shape: box, material: white, size: [0.6, 0.5, 1.8], pose: {position: [3.5, 1.0, 0.9]}}
render:
  max_bounces: 1                # interreflection on, but capped: this scene is about interference
  indirect_noise_target: 0.05   # and 1024 samples cost > 10 min per camera on 2 cores; 64 cost
  max_samples: 64               # ≈ 36 s CPU per camera (measured 17:05 UTC, 2 cores shared)
  bin_width_m: 0.02
  seed: 2
