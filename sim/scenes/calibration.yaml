# Calibration setup — seed 000 Sec. 4.2, Fig. 4: "We point the laser at the sensor at short range
# using a neutral density filter with 5.8 % translucency to avoid overexposure and a diffusor to
# ensure a uniform light distribution on the sensor." The impulse response of every pixel is one
# Dirac at a known short path length (no multipath, by design), so whatever the measured phase
# and amplitude deviate from it is the sensor's systematic error: the calibration node (issue 5)
# records its per-pixel table from this scene.
#
# Modelled with one synthetic Dirac (the light → filter → diffuser → sensor path, 0.30 m) and the
# OPT8241-class sensor with its fixed-pattern noise on (per-pixel phase offset RMS 0.05 rad at the
# base frequency, gain RMS 3 %), square-wave modulation with harmonics (the arccos scheme removes
# them, seed 000 Eq. 3) and 5 % outlier takes (Sec. 6: 5–10 % of takes are glitched; the
# calibration must discard them before averaging).
# Exposure: weight 0.6 (the ND filter's 5.8 % already folded in) → N ≈ 1e4·0.6 = 6000 e mean per
# quad (1 ms, S_0 = L_0 = ½, k = 4e7 e/s), the in-phase bucket ≈ 12000 e = 60 % of the 20000 e
# full well, +3σ gain pattern (9 %) → 13100 e: never saturates; shot-noise SNR ≈ 77 per quad.
name: calibration
description: Light pointed at the sensor through a diffuser, one Dirac per pixel, FPN on (seed 000 Fig. 4).
cameras:
  - name: tof0
    width: 320
    height: 240
    intrinsics: {fov_deg: 74}
    sensor:
      fpn_phase_rad: 0.05
      fpn_amplitude: 0.03
      fpn_correlation_px: 8
      outlier_probability: 0.05
      thermal_drift_rad_per_s: 0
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
      takes: 20
lights:
  - {name: laser0, device: tof0, colocated: true, power: 1}
synthetic_returns:
  - {path_length_m: 0.30, weight: 0.6}
render:
  seed: 4
