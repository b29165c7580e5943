# Target behind fog — seed 002 Sec. 6, Fig. 12: "We use a fog machine to obscure the direct
# line-of-sight from the camera to the moving object ... The frequency gating mechanism of the
# orthogonal frequencies ... separates all direct and global illumination that was not affected by
# motion from that affected by motion." A homogeneous medium (single scattering, Henyey–Greenstein)
# fills the scene; a paddle rotating behind it is what the heterodyne quads (heterodyne_cycles = 1)
# must reveal while the homodyne amplitude is dominated by fog backscatter.
#
# Geometry (world: x forward, y left, z up): camera and colocated light at the origin looking +x;
# a static wall at x = 5 m; a 0.3 m × 0.1 m paddle at (3.5, 0, 0), facing the camera, spinning about
# the vertical axis through its centre at 10 rev/s (ω = 62.83 rad/s; edge speed 9.4 m/s radial).
# duration 0.1 s = 1 revolution = 3 frames at 30 fps (seamless loop).
# Fog: σ_s = 0.15 /m, σ_a = 0.01 /m (σ_t = 0.16 /m: meteorological visibility 3.9/σ_t ≈ 24 m),
# g = 0.85 (fog droplets scatter forward). Round-trip transmittance to the paddle exp(−0.16·7)
# = 0.33, to the wall exp(−0.16·10) = 0.20.
# Exposure (1 ms, ≈ 1e4·w e mean per quad, full well 20000 e), power 60: paddle (cos θ_i = 1 at
# t = 0) w = 60·0.7/π/12.25·0.33 = 0.36 → 3600 e; wall w = 60·0.8/π/25·0.20 = 0.12 → 1200 e;
# fog backscatter w ≈ P·σ_s·p_HG(π)·∫ e^{−2σ_t r}/r² dr ≈ 60·0.15·0.0035/r_0 ≈ 0.31 for a
# near limit r_0 = 0.1 m (p_HG(π) = (1 − g²)/(4π(1 + g)³) = 0.0035 /sr): the same order as the
# paddle, and arriving earlier — the veil of Fig. 12.
name: fog
description: Rotating paddle behind homogeneous fog, heterodyne capture on (seed 002 Fig. 12).
duration_s: 0.1
cameras:
  - name: tof0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    pose: {position: [0, 0, 0], look_at: [5, 0, 0], up: [0, 0, 1]}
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
  - {name: laser0, device: tof0, colocated: true, power: 60}
materials:
  - {name: wall, kind: lambertian, albedo: 0.8}
  - {name: paddle, kind: lambertian, albedo: 0.7}
objects:
  - name: background
    shape: rectangle
    material: wall
    pose: {position: [5, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [8, 6]
  - name: paddle
    shape: rectangle
    material: paddle
    size: [0.3, 0.1]
    pose: {position: [3.5, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    motion: {angular_velocity_radps: [0, 0, 62.83], pivot: [3.5, 0, 0]}
medium:
  scattering_per_m: 0.15
  absorption_per_m: 0.01
  anisotropy: 0.85
render:
  max_bounces: 0
  bin_width_m: 0.02
  seed: 12
