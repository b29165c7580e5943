# Fig. 11b single-pixel case, three continuous returns — seed 000 Sec. 6.1, Fig. 11(b): "three
# continuous returns modeled by exponentially modified Gaussians [Heide et al. 2014]", sinusoidal
# modulation, SNR 70:1; measurements at 0, 23, 46, 69 MHz (m = 3, f = 23 MHz).
# Returns (optical path length; Gaussian σ, exponential mean decay; total weight):
#   2.3983 m (τ = 8 ns),  σ 0.06 m, decay 0.30 m, weight 0.25
#   3.8973 m (τ = 13 ns), σ 0.06 m, decay 0.45 m, weight 0.15
#   5.6962 m (τ = 19 ns), σ 0.06 m, decay 0.60 m, weight 0.10
# The third is weakest and widest — the one SRA loses in the paper.
#
# SNR 70:1 as in fig11a_sparse.yaml: W = 0.25 + 0.15 + 0.10 = 0.5 → N = 1e4·W = 5000 e mean per
# bucket, σ = sqrt(5000 + 100 ambient + 36 read) = 71.7 e, N/σ = 69.8 ≈ 70:1. 16 × 16 pixels with
# identical returns and no fixed pattern, drift or outliers: statistics over pixels are noise.
name: fig11b_emg
description: Single-pixel study, three EMG returns at SNR 70:1 (seed 000 Fig. 11b).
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
      phase_scheme: single
      phase_steps: 1
      zeroth_moment: unmodulated
lights:
  - {name: source, device: pixel, colocated: true, power: 1}
synthetic_returns:
  - {path_length_m: 2.3983, weight: 0.25, sigma_m: 0.06, decay_m: 0.30}
  - {path_length_m: 3.8973, weight: 0.15, sigma_m: 0.06, decay_m: 0.45}
  - {path_length_m: 5.6962, weight: 0.10, sigma_m: 0.06, decay_m: 0.60}
render:
  bin_width_m: 0.01
  seed: 12
