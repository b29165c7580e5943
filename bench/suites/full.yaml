# The full bench suite (issue 6; docs/bench.md): `tofpipe bench --suite bench/suites/full.yaml`.
# Budget: ≲ 15 min CPU on 2 cores, so the sweeps run at 160×120 (the headline rows at the scene's
# 320×240) with fewer takes than the scenes' own.
#
# Frequencies. m·f must respect the camera's modulation limits. Every scene camera gets the seed
# 000 prototype's limits (PMD CamBoard nano as modified by Heide et al. 2013: 23..92 MHz measured
# for m = 4), light up to 100 MHz, and the lower light limit is opened to 5 MHz (an explicit
# override for this study: the 12 MHz default would forbid m ≥ 7 inside 100 MHz). Base frequency:
# 23 MHz for m ≤ 4 (the paper's), then the largest whole MHz with m·f ≤ 100 MHz.
# SNR levels: nominal |b₁|/σ(b₁) of one output frame; the exposure is scaled to reach them
# (snr_measured is what it reached), `scene` = the scene's own exposure.
name: full
description: All six methods over sparse and diffuse scenes, m = 2..8, SNR sweeps and two-return stability maps.
calibration_takes: 20
speed_min_seconds: 0.2
cdf_pixels: 400
limits: {light_min_hz: 5.0e6, light_max_hz: 100.0e6, sensor_max_hz: 100.0e6}
frequencies:
  - {m: [2, 3, 4], hz: [23.0e6]}
  - {m: [5], hz: [20.0e6]}
  - {m: [6], hz: [16.0e6]}
  - {m: [7], hz: [14.0e6]}
  - {m: [8], hz: [12.0e6]}
scenes:
  # seed 000 Fig. 11a / 11b single-pixel studies (16×16 identical pixels, SNR 70:1)
  - {name: fig11a_sparse, path: sim/scenes/fig11a_sparse.yaml, kind: sparse}
  - {name: fig11b_emg, path: sim/scenes/fig11b_emg.yaml, kind: diffuse}
  # direct + two planar mirrors (seed 000 Figs. 1, 6); 8 of its 30 takes
  - {name: mirror_wall, path: sim/scenes/mirror_wall.yaml, kind: sparse, width: 160, height: 120, takes: 8}
  # diffuse corner, camera and light side by side (seed 000 Fig. 12); 256 indirect samples
  - {name: corner_range, path: sim/scenes/corner_range.yaml, kind: diffuse, width: 160, height: 120, max_samples: 256}
  # an external transient cube (32×24×128 bins): continuous returns
  - {name: cube_example, path: sim/scenes/transient_cube_example.yaml, kind: diffuse}
  # headline rows at the scenes' full resolution
  - {name: corner_range_320, path: sim/scenes/corner_range.yaml, kind: diffuse, max_samples: 256}
  - {name: mirror_wall_320, path: sim/scenes/mirror_wall.yaml, kind: sparse, takes: 8}
runs:
  # error and speed against m
  - scenes: [fig11a_sparse, fig11b_emg, mirror_wall, corner_range, cube_example]
    methods: [naive, two_frequency, two_dirac, mese, pisarenko, adaptive]
    m: [2, 3, 4, 5, 6, 7, 8]
    snr: [scene]
  # error against SNR (with the CRLB): fine steps on the single-pixel scenes, three on the images
  - scenes: [fig11a_sparse, fig11b_emg]
    methods: [naive, two_frequency, two_dirac, mese, pisarenko, adaptive]
    m: [4]
    snr: [5, 10, 20, 50, 100, 200, 500]
  - scenes: [mirror_wall, corner_range]
    methods: [naive, two_frequency, two_dirac, mese, pisarenko, adaptive]
    m: [4]
    snr: [10, 30, 100]
  # base frequency at m = 3 (23 MHz is in the first block)
  - scenes: [fig11a_sparse, mirror_wall]
    methods: [naive, two_frequency, mese, pisarenko, adaptive]
    m: [3]
    snr: [scene]
    base_frequency_hz: [16.0e6, 30.0e6]
  # headline rows, 320×240
  - scenes: [corner_range_320, mirror_wall_320]
    methods: [naive, two_frequency, two_dirac, mese, pisarenko, adaptive]
    m: [4]
    snr: [scene]
maps:
  - {scene: corner_range, m: 4}
  - {scene: mirror_wall, m: 4}
  - {scene: cube_example, m: 4}
  - {scene: corner_range_320, m: 4}
  - {scene: mirror_wall_320, m: 4}
stability:
  methods: [naive, two_frequency, two_dirac, mese, pisarenko, adaptive]
  m: [4]
  trials_width: 8
  trials_height: 8
  first_path_m: 3.0
  first_weight: 0.3
  separation_m: [0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.25, 1.5]
  snr: [5, 10, 20, 50, 100, 200, 500, 1000]
  snr_map_strength: 0.5
  strength: [0.1, 0.2, 0.3, 0.5, 0.7, 1.0]
  strength_map_snr: 100
