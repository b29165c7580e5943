# Projectile — seed 002 (Heide et al., Doppler ToF), Fig. 9: "a bullet flying at about 99 m/s",
# captured as homodyne plus orthogonal heterodyne frames (Eqs. 6–8): the heterodyne quads run the
# sensor at f + k/T with k = heterodyne_cycles = 1, so static surfaces integrate to zero and only
# the Doppler-shifted light of the projectile remains.
#
# Geometry (world: x forward, y left, z up). Camera and colocated light at the origin looking +x;
# a static diffuse background wall at x = 3 m. The projectile, a sphere of radius 2.5 cm (a toy
# gun pellet is ~1 cm; enlarged so it covers ~7 px at 320×240: pixel footprint at 1.5 m =
# 2·1.5·tan 37°/320 = 7.1 mm), flies at |v| = 99 m/s, 20° towards the camera:
#   v = 99·(−sin 20°, cos 20°, 0) = (−33.86, 93.03, 0) m/s,
# passing C = (1.5, 0, 0) at t_c = 1/30 s + 6 ms = 0.0393 s, i.e. starting at
#   p(0) = C − v·t_c = (2.831, −3.656, 0) m.
# It is in view (|y|/x < tan 37°) for t ∈ [0.0282, 0.0511] s: during frame 1's quads
# (12 quads × 1 ms from t = 0.0333 s) and not during frames 0 and 2 — the loop of 3 frames
# (duration 0.1 s at 30 fps) holds static-background frames before and after the pass.
# Radial speed towards the camera, 99·sin(20° − θ) at bearing θ: 83 m/s approaching at the right
# image edge (θ = −37°), 34 m/s at the centre, 29 m/s receding at the left edge. Doppler at the
# centre: Δf = 2 v f/c = 2·33.86·60e6/3e8 = 13.6 Hz; x = Δf·T = 0.0136 (seed 002 Eq. 8 ratio
# r = −x/(k − x) ≈ −0.0137). f = 60 MHz, m = 1 (60 MHz is within the board's reliable 65 MHz).
#
# Exposure (1 ms, ≈ 1e4·w e mean per quad, peak 2e4·w, full well 20000 e): wall w = 6·0.8/π/9
# = 0.17 → 1700 e; projectile at 1.5 m w = 6·0.8/π/2.25 = 0.68 → 6800 e mean, 13600 e peak (if it
# covered a pixel for the whole exposure; it moves ~0.1 m per quad, so it fills each pixel only
# for a fraction of it).
name: projectile
description: Sphere flying at 99 m/s past a static wall, heterodyne capture on (seed 002 Fig. 9).
duration_s: 0.1
cameras:
  - name: tof0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [0, 0, 0], look_at: [3, 0, 0], up: [0, 0, 1]}
    capture:
      base_frequency_hz: 60.0e6
      order: 1
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
      heterodyne_cycles: 1
lights:
  - {name: laser0, device: tof0, colocated: true, power: 6}
materials:
  - {name: wall, kind: lambertian, albedo: 0.8}
  - {name: pellet, kind: lambertian, albedo: 0.8}
objects:
  - name: background
    shape: rectangle
    material: wall
    pose: {position: [3, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [6, 4]
  - name: projectile
    shape: sphere
    material: pellet
    radius: 0.025
    pose: {position: [2.831, -3.656, 0]}
    motion: {velocity_mps: [-33.86, 93.03, 0]}
render:
  max_bounces: 0
  seed: 9
