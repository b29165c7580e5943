# Stability — issue 5, acceptance "Stability": "a region at 10:1 SNR and a saturated patch give
# flagged pixels and no NaN in any output". One wall with four kinds of pixels, seen with the
# default capture of an OPT8241-class camera (m = 3 at 23 MHz, b_0 at 0.9 MHz, 1 take per frame).
# tests/stability_test.cpp runs it through calibration and every range method; docs/pipeline.md
# ("Stability") has what it measured.
#
# Geometry (world: x forward, y left, z up). Camera and colocated light at the origin, looking +x;
# fov 74° (fx = fy = 160 / tan 37° = 212.3 px at 320×240, principal point (159.5, 119.5)); a world
# point (x, y, z) lands on u = 159.5 − 212.3·y/x, v = 119.5 − 212.3·z/x.
#   (c) normal : grey wall, x = 3.0 m, y ∈ [−2.8, 0.9] m, z ∈ [−2, 2] m (albedo 0.8).
#   (a) 10:1   : matt black patch 5 mm in front of the wall, y ∈ [−2.1, −0.9], z ∈ [−0.9, 0.9]
#                (albedo 0.065): u ∈ [223, 308], v ∈ [56, 183] at 320×240 (the image's right).
#   (b) bright : retro-reflective-ish sign at x = 1.0 m, y ∈ [−0.15, 0.25], z ∈ [−0.55, −0.15]
#                (albedo 1.0): u ∈ [106, 191], v ∈ [151, 236] (lower middle).
#   (d) sky    : nothing for y > 0.9 m: the left columns u < 96 see no surface (zero signal).
#
# Exposure (1 ms per quad, 50 % square waves: a weight w gives ≈ 1e4·w e mean per quad, the
# in-phase bucket up to ≈ 2e4·w e; ambient 2e5 e/s · 1e-3 s · ½ = 100 e; full well 20000 e;
# w = P·ρ/π·cos θ_i/d², power P = 8):
#   (c) wall centre     : w = 8·0.8/π/9 = 0.226 → 2260 e mean, 4500 e peak: shot-noise SNR ≈ 40.
#   (a) black patch     : d² = 9 + 1.5² = 11.25, cos θ_i = 0.894: w = 8·0.065/π·0.894/11.25 =
#                         0.0132 → ≈ 130 e mean per quad. Noise per quad σ = sqrt(130 + 100
#                         ambient + 6² read) ≈ 16.3 e; |b_1| ≈ (8/π²)·130 e against σ_b1 ≈ 2σ
#                         (two bucket differences) gives ≈ 6:1 per take raw, and the calibration's
#                         0.6 px Gaussian (Σ w² ≈ 0.25 → noise × ½) ≈ 12:1 by this estimate, which
#                         ignores the phase scheme's and the fixed pattern's share. The test
#                         measures 10.2: |mean b_1| / σ(b_1) over 16 takes, asserted 10 ± 2 (SNR
#                         definition in tests/stability_test.cpp and docs/pipeline.md). The albedo
#                         was chosen for it (0.05 gave 8.4).
#   (b) sign at 1.0 m   : w = 8·1.0/π·cos θ_i/d² ≈ 2.55·0.93/1.1 ≈ 2.1 → ≈ 21000 e mean per
#                         quad, above the 20000 e full well: the raw buckets clip at the ADC
#                         maximum (the sim writes 2^12 − 1 = 4095 DN for a full well).
#   (d) sky             : ambient only (100 e per quad, no modulation): no return; the measured
#                         b_0 = |b_0 / c_0| reads its noise, ≈ 4 DN (docs/pipeline.md "Stability").
# Edges between regions are mixed pixels (two returns in one pixel); the test leaves a 2 px band.
# No interreflection (max_bounces 0): the sign would light the wall by ~1e-3 of the direct light,
# which changes nothing here and costs render time.
name: stability
description: Wall with a 10:1-SNR black patch, a saturating close sign and empty sky (issue 5 stability).
duration_s: 0
cameras:
  - name: tof0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}          # OPT8241: 74° × 59° (seed 002 Sec. 4)
    pose: {position: [0, 0, 0], look_at: [3.0, 0, 0], up: [0, 0, 1]}
    capture:                           # scene.hpp's default capture, written out
      base_frequency_hz: 23.0e6
      order: 3
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: arccos
      phase_steps: 8
      zeroth_moment: low_frequency
      zeroth_frequency_hz: 0.9e6
      takes: 1
lights:
  - {name: laser0, device: tof0, colocated: true, power: 8}
materials:
  - {name: grey_wall, kind: lambertian, albedo: 0.8}
  - {name: black_paint, kind: lambertian, albedo: 0.065}
  - {name: bright_sign, kind: lambertian, albedo: 1.0}
objects:
  - name: wall                         # size [along −y, along z]: local x = up × normal = −y
    shape: rectangle
    material: grey_wall
    pose: {position: [3.0, -0.95, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [3.7, 4.0]
  - name: black_patch
    shape: rectangle
    material: black_paint
    pose: {position: [2.995, -1.5, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [1.2, 1.8]
  - name: bright_sign
    shape: rectangle
    material: bright_sign
    pose: {position: [1.0, 0.05, -0.35], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [0.4, 0.4]
render:
  max_bounces: 0
  bin_width_m: 0.02
  seed: 1
