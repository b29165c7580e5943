# Fig. 11a single-pixel case, sparse returns — seed 000 Sec. 6.1, Fig. 11(a): synthetic data with
# sinusoidal modulation, "an ideal case for all techniques"; the Dirac-δ model and SPUMIC it is
# compared with target two sparse returns, so: two Diracs. Our methods use measurements at 0, 23,
# 46, 69 MHz (m = 3, f = 23 MHz, b_0 as an unmodulated quad pair, i.e. the 0 Hz measurement).
# Returns: τ = 8 ns and 14 ns time of flight → optical path c·τ = 2.398 m and 4.197 m.
#
# Every pixel of the 16 × 16 camera sees the same returns and fixed-pattern noise, drift and
# outliers are off, so statistics over the 256 pixels are pure noise statistics.
# SNR 70:1 (the gray curves of Fig. 11): per quad, sine light and gate in [0, 1] (S_0 = L_0 = ½)
# give N = T·k·S_0·L_0·W = 1e-3 s · 4e7 e/s · ¼ · W = 1e4·W electrons mean per bucket; with
# W = 0.3 + 0.2 = 0.5 → N = 5000 e. Noise per bucket σ = sqrt(N + ambient + read²)
# = sqrt(5000 + 2e5·1e-3·½ + 6²) = sqrt(5136) = 71.7 e → SNR = N/σ = 69.8 ≈ 70:1.
# For the noise-free (red) curves set shot_noise: false and read_noise_electrons: 0.
name: fig11a_sparse
description: Single-pixel study, two sparse Dirac returns at SNR 70:1 (seed 000 Fig. 11a).
cameras:
  - name: pixel
    width: 16
    height: 16
    intrinsics: {fov_deg: 10}
    sensor:
      light_waveform: {shape: sine, harmonics: 1}
      sensor_waveform: {shape: sine, harmonics: 1}
      shot_noise: true
      read_noise_electrons: 6
      ambient_electrons_per_s: 2.0e5
      fpn_phase_rad: 0
      fpn_amplitude: 0
      thermal_drift_rad_per_s: 0
      outlier_probability: 0
    capture:
      base_frequency_hz: 23.0e6
      order: 3
      exposure_s: 1.0e-3
      frame_rate_hz: 30
      phase_scheme: single      # the modulation is already sinusoidal
      phase_steps: 1
      zeroth_moment: unmodulated
lights:
  - {name: source, device: pixel, colocated: true, power: 1}
synthetic_returns:
  - {path_length_m: 2.3983, weight: 0.3}    # τ = 8 ns
  - {path_length_m: 4.1971, weight: 0.2}    # τ = 14 ns
render:
  seed: 11
