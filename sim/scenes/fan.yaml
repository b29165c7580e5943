# Rotating fan — issue 4 §4 "a rotating fan": radial velocities that vary across one object, for
# the Doppler pipeline (seed 002 Eqs. 6–8, heterodyne_cycles = 1 as in projectile.yaml).
#
# Geometry (world: x forward, y left, z up). Camera and colocated light at the origin looking +x,
# a static wall at x = 3 m. Fan hub H = (1.5, 0, 0) (a static sphere, r = 4 cm); the fan axis
# a = (−1, 1, 0)/√2 is tilted 45° from the line of sight so the blades move along it. Four
# rectangular blades 5 cm × 18 cm, centres 13 cm from the axis along e1 = (0, 0, 1),
# e2 = a × e1 = (1, 1, 0)/√2, −e1, −e2 (blade plane ⊥ a, blade length along its radius).
# Rotation 20 rev/s about a through H: ω = 2π·20 = 125.66 rad/s, angular_velocity = ω·a
# = (−88.86, 88.86, 0) rad/s, tip speed ω·0.22 m = 27.6 m/s. The blade along +e1 moves along
# ω·r·(a × e1) = ω·r·e2, whose component along the line of sight (+x) is ω·r/√2: 19.5 m/s
# receding at its tip; the −e1 blade approaches at 19.5 m/s; the ±e2 blades move along ∓e1 (z),
# radial ≈ 0 — a full range of radial velocities on one object.
# duration 0.1 s = 2 revolutions = 3 frames at 30 fps: the loop is seamless.
#
# Exposure (1 ms, ≈ 1e4·w e mean per quad): blades at ~1.5 m w = 6·0.8/π·cos θ/2.25 ≈ 0.48
# (cos 45°) → 4800 e mean, 9600 e peak; wall 0.17 → 1700 e.
name: fan
description: Four-blade fan at 20 rev/s, axis tilted 45° to the view (radial velocities on the blades).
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
  - {name: blade, kind: lambertian, albedo: 0.7}
objects:
  - name: background
    shape: rectangle
    material: wall
    pose: {position: [3, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}
    size: [6, 4]
  - name: hub
    shape: sphere
    material: blade
    radius: 0.04
    pose: {position: [1.5, 0, 0]}
  - name: blade_0
    shape: rectangle
    material: blade
    size: [0.05, 0.18]
    pose: {position: [1.5, 0, 0.13], normal: [-0.70711, 0.70711, 0], up: [0, 0, 1]}
    motion: {angular_velocity_radps: [-88.86, 88.86, 0], pivot: [1.5, 0, 0]}
  - name: blade_1
    shape: rectangle
    material: blade
    size: [0.05, 0.18]
    pose: {position: [1.59192, 0.09192, 0], normal: [-0.70711, 0.70711, 0], up: [0.70711, 0.70711, 0]}
    motion: {angular_velocity_radps: [-88.86, 88.86, 0], pivot: [1.5, 0, 0]}
  - name: blade_2
    shape: rectangle
    material: blade
    size: [0.05, 0.18]
    pose: {position: [1.5, 0, -0.13], normal: [-0.70711, 0.70711, 0], up: [0, 0, -1]}
    motion: {angular_velocity_radps: [-88.86, 88.86, 0], pivot: [1.5, 0, 0]}
  - name: blade_3
    shape: rectangle
    material: blade
    size: [0.05, 0.18]
    pose: {position: [1.40808, -0.09192, 0], normal: [-0.70711, 0.70711, 0], up: [-0.70711, -0.70711, 0]}
    motion: {angular_velocity_radps: [-88.86, 88.86, 0], pivot: [1.5, 0, 0]}
render:
  max_bounces: 0
  seed: 20
