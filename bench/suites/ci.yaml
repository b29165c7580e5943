# CI subset of bench/suites/full.yaml (bench_regression_test, docs/bench.md): the two single-pixel
# scenes of seed 000 Fig. 11 and a few stability cells. Every configuration here is also one of
# the full suite's (same scene sizes, takes, seeds, frequencies), so bench/suites/ci_thresholds.yaml
# comes from the full run plus a margin. ≲ 60 s in Release.
name: ci
description: Fast regression subset of the full bench suite (accuracy thresholds, never timings).
calibration_takes: 20
speed_min_seconds: 0.02    # speed is not checked in CI; keep the repetitions short
cdf_pixels: 400         # as the full suite: the same pixels enter cdf_error
limits: {light_min_hz: 5.0e6, light_max_hz: 100.0e6, sensor_max_hz: 100.0e6}
frequencies:
  - {m: [2, 3, 4], hz: [23.0e6]}
  - {m: [5], hz: [20.0e6]}
  - {m: [6], hz: [16.0e6]}
  - {m: [7], hz: [14.0e6]}
  - {m: [8], hz: [12.0e6]}
scenes:
  - {name: fig11a_sparse, path: sim/scenes/fig11a_sparse.yaml, kind: sparse}
  - {name: fig11b_emg, path: sim/scenes/fig11b_emg.yaml, kind: diffuse}
runs:
  - scenes: [fig11a_sparse, fig11b_emg]
    methods: [naive, two_frequency, two_dirac, mese, pisarenko, adaptive]
    m: [4]
    snr: [scene, 20]
stability:
  methods: [naive, two_dirac, mese, pisarenko, adaptive]
  m: [4]
  trials_width: 8
  trials_height: 8
  separation_m: [0.3, 1.0]
  snr: [100]
  snr_map_strength: 0.5
  strength: [1.0]
  strength_map_snr: 100
