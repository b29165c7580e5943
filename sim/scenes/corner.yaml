# Corner, left wall lit only — seed 000 Figs. 10 and 12 (f = 23 MHz, m = 4, b_0 measured: "Thanks
# to the measurement of the zeroth moment ... a sharp peak for directly lit parts and a smooth
# peak for indirectly lit parts"). Diffuse interreflection, one bounce.
#
# Geometry (world: x forward, y left, z up). Camera at the origin looking +x at a vertical
# 90° corner whose edge is the line x = 2.5 m, y = 0. Left wall: points (2.5 − s, s, z), s ∈ [0, 2],
# normal (−1, −1, 0)/√2; right wall: points (2.5 − s, −s, z), normal (−1, 1, 0)/√2; both 3.2 m
# tall (|z| ≤ 1.6), so they fill the 74° × 59° view. The light is a separate source at
# (0.5, −1.0, 0) (right of the camera) aimed at the left wall's centre (1.5, 1.0, 0): axis
# (1, 2, 0)/√5. The corner edge lies 36.9° off that axis (cos = (1,2)·(2,1)/5 = 0.8) and every
# right-wall point further, so a 30° beam lights only the left wall; the light sits inside the
# corner's open wedge, so nothing occludes it. The right wall receives light only by one diffuse
# bounce off the left wall (render.max_bounces: 1).
#
# Exposure (1 ms, 50 % square waves: ≈ 1e4·w e mean per quad, peak ≈ 2e4·w e, full well 20000 e):
# left-wall centre d = √5 = 2.236 m, cos θ_i = (1,2)·(1,1)/(√5·√2) = 0.949:
# w = 8 · 0.8/π · 0.949/5 = 0.387 → ≈ 3900 e mean, 7700 e peak. The right wall's one-bounce
# light is roughly albedo/π × the left wall's solid angle (~1 sr) × that: w ≈ 0.05–0.1, 500–1000 e.
name: corner
description: Diffuse corner, only the left wall lit directly (separate beam); seed 000 Figs. 10, 12.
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
      takes: 40              # Fig. 10: 40 takes (averaged downstream)
lights:
  - name: spot
    device: tof0            # modulated by the camera's capture, but placed apart from it
    colocated: false
    pose: {position: [0.5, -1.0, 0], look_at: [1.5, 1.0, 0]}
    power: 8
    beam_half_angle_deg: 30
materials:
  - {name: white_wall, kind: lambertian, albedo: 0.8}
objects:
  - name: left_wall
    shape: rectangle
    material: white_wall
    pose: {position: [1.5, 1.0, 0], normal: [-1, -1, 0], up: [0, 0, 1]}
    size: [2.8284, 3.2]     # s ∈ [0, 2] along the wall: 2·√2 m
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
