# External transient cube — issue 4 §1: "a time-resolved impulse response per pixel, rendered by
# another transient renderer ... NumPy .npy (H, W, T), with its bin width in optical path length
# (m), and pass it through the same sensor model." transient_cube_example.npy beside this file is
# written by make_example_cube.py (32 × 24 px, 128 bins of 0.05 m from 2.0 m: a tilted diffuse
# plane at ≈ 2.2 m with a direct Dirac split between two bins and a 15 % exponential
# interreflection tail). The cube's path is relative to this file's folder; its format comes
# from the extension (.npy or .exr).
# Exposure: the cube holds weights 0.025–0.073 a.u. per pixel (power-1 light); scale 8 makes them
# 0.2–0.58 → ≈ 2000–5800 e mean per quad at 1 ms (≈ 1e4·w e, peak ≈ 2e4·w < 20000 e full well).
name: transient_cube_example
description: A 32×24×128 external transient cube (.npy) through the sensor model.
cameras:
  - name: tof0
    width: 32
    height: 24
    intrinsics: {fov_deg: 40}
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
lights:
  - {name: laser0, device: tof0, colocated: true, power: 1}
transient_cube:
  path: transient_cube_example.npy
  bin_width_m: 0.05
  start_m: 2.0
  scale: 8
  camera: tof0
render:
  seed: 3
