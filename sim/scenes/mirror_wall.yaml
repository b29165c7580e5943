# Mirror wall — seed 000 (Kolb/Peters et al., moments), Figs. 1 and 6: a diffuse wall lit directly
# and through two planar mirrors, so most wall pixels see three returns. f = 23 MHz, m = 4
# (Fig. 6: "Four moments are measured"), b_0 at 900 kHz (Sec. 6).
#
# Geometry (world: x forward, y left, z up). Camera and colocated light at the origin, looking +x.
# Wall: x = 2.5 m, facing the camera. Mirror A: the plane y = +1.3 m, x in [0.6, 1.7] m, facing
# −y. Mirror B: the plane y = −1.8 m, x in [0.8, 2.0] m, facing +y. Image sources of the light
# (image method): A → (0, 2.6, 0), B → (0, −3.6, 0).
# Hand computation for the centre pixel (camera ray along +x, wall point W = (2.5, 0, 0)):
#   direct       : |L W| + |W C| = 2.5 + 2.5                                  = 5.0000 m (16.68 ns)
#   via mirror A : |A' W| + 2.5 = sqrt(2.5² + 2.6²) + 2.5 = 3.6069 + 2.5        = 6.1069 m (20.37 ns)
#                  (the segment A'W crosses y = 1.3 at x = 1.25 ∈ [0.6, 1.7]: it hits the mirror)
#   via mirror B : |B' W| + 2.5 = sqrt(2.5² + 3.6²) + 2.5 = 4.3829 + 2.5        = 6.8829 m (22.96 ns)
#                  (B'W crosses y = −1.8 at x = 1.25 ∈ [0.8, 2.0])
# All below c/f = 13.03 m, so unambiguous at 23 MHz. Mirror A lights the wall for y ∈ [−2.8,
# 0.69] m, mirror B for y ∈ [−1.35, 2.03] m: the band y ∈ [−1.35, 0.69] m sees three returns.
# No second-order mirror paths exist (A→B lands at x ≥ 2.03 > 2.0, B→A at x ≥ 2.18 > 1.7), the
# mirrors shadow no visible wall point, and the camera (|y|/x ≤ tan 37° = 0.754) sees neither
# mirror (A: 1.3/1.7 = 0.765, B: 1.8/2.0 = 0.9), so nothing but these three paths reaches a pixel.
#
# Exposure (defaults of an OPT8241-class sensor, 1 ms per quad, 50 % square waves): a weight w
# gives ≈ T·k·S_0·L_0·w = 1e-3 s · 4e7 e/s · 0.25 · w = 1e4·w electrons mean per quad, the
# in-phase bucket up to ≈ 2e4·w e; ambient ≈ 2e5 e/s · 1e-3 s · 0.5 = 100 e; full well 20000 e.
# Centre pixel, power 8: direct w = 8·0.8/π/2.5² = 0.326, via A 8·0.9·0.8/π·(2.5/3.607)/13.01
# = 0.098, via B 8·0.9·0.8/π·(2.5/4.383)/19.21 = 0.054 → ≈ 4800 e mean, < 9600 e peak (half full
# well); the image corners (d = 3.43 m) get ≈ 1300 e mean. Shot-noise SNR ≈ 40–70 per quad.
name: mirror_wall
description: Diffuse wall lit directly and via two planar mirrors (three returns), seed 000 Figs. 1, 6.
duration_s: 0
cameras:
  - name: tof0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}          # OPT8241: 74° × 59° (seed 002 Sec. 4)
    pose:
      position: [0, 0, 0]
      look_at: [2.5, 0, 0]
      up: [0, 0, 1]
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
      takes: 30              # Fig. 6: 30 averaged takes (averaged downstream)
lights:
  - name: laser0
    device: tof0
    colocated: true
    power: 8
materials:
  - {name: wall, kind: lambertian, albedo: 0.8}
  - {name: mirror, kind: mirror, reflectance: 0.9, roughness_rad: 0}
objects:
  - name: wall
    shape: rectangle
    material: wall
    pose: {position: [2.5, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [5.0, 3.2]
  - name: mirror_a
    shape: rectangle
    material: mirror
    pose: {position: [1.15, 1.3, 0], normal: [0, -1, 0], up: [0, 0, 1]}
    size: [1.1, 2.0]
  - name: mirror_b
    shape: rectangle
    material: mirror
    pose: {position: [1.4, -1.8, 0], normal: [0, 1, 0], up: [0, 0, 1]}
    size: [1.2, 2.0]
render:
  max_bounces: 0        # a flat wall cannot light itself; the mirror paths are specular (image method)
  bin_width_m: 0.02
  seed: 1
