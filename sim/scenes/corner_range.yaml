# Corner, range imaging benchmark — seed 000 Sec. 6.2, Fig. 12: "we place camera and light source
# next to each other and capture a diffuse corner. This is a prime example of diffuse multipath
# interference." f = 23 MHz, 4 averaged takes (Fig. 12 caption), m = 4 with b_0 measured.
# Issue 5 measures range MAE on this scene against the ground-truth first-surface range.
#
# Geometry as corner.yaml (corner edge at x = 2.5 m, walls at ±45°, 3.2 m tall), but the light is
# colocated with the camera and lights both walls. A single-frequency reconstruction overestimates
# range near the edge, where the indirect paths (≈ one wall-to-wall bounce) are strongest.
#
# Exposure (1 ms, ≈ 1e4·w e mean per quad, peak ≈ 2e4·w e, full well 20000 e): at the corner
# edge d = 2.5 m, cos θ_i = cos 45°: w = 8·0.8/π·0.707/6.25 = 0.23 → 2300 e mean; at the walls'
# near ends (0.5, ±2, z=0) d = 2.06 m, cos θ_i = 0.858: w = 8·0.8/π·0.858/4.25 = 0.41 → 4100 e
# mean, 8200 e peak; interreflection adds ~10–25 % near the edge.
name: corner_range
description: Diffuse corner with camera and light side by side (range MAE benchmark); seed 000 Fig. 12.
cameras:
  - name: tof0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [0, 0, 0], look_at: [2.5, 0, 0], up: [0, 0, 1]}
    limits:                            # seed 000's prototype (PMD CamBoard nano, modified
      light_max_hz: 100.0e6            # Heide et al. 2013 setup) measured 23..92 MHz for m = 4;
      sensor_max_hz: 100.0e6           # the OPT8241 defaults (80 / 95 MHz) would reject m = 4
    capture:
      base_frequency_hz: 23.0e6
      order: 4
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
      takes: 4
lights:
  - {name: laser0, device: tof0, colocated: true, power: 8}
materials:
  - {name: white_wall, kind: lambertian, albedo: 0.8}
objects:
  - name: left_wall
    shape: rectangle
    material: white_wall
    pose: {position: [1.5, 1.0, 0], normal: [-1, -1, 0], up: [0, 0, 1]}
    size: [2.8284, 3.2]
  - name: right_wall
    shape: rectangle
    material: white_wall
    pose: {position: [1.5, -1.0, 0], normal: [-1, 1, 0], up: [0, 0, 1]}
    size: [2.8284, 3.2]
render:
  max_bounces: 1
  indirect_noise_target: 0.01
  max_samples: 4096
  bin_width_m: 0.02
  seed: 1
