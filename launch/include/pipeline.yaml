# The processing chain after a camera source (the sim node, later the capture node), issue 5:
#   /tofpipe/<camera>/raw → calibration → /moments → range → /range, /points → file_writer, monitor
# Included by launch/sim.yaml and launch/sim_corner.yaml; arguments it does not get from its
# include take the includer's value of the same name, then the defaults below (docs/pipeline.md).
args:
  camera: {default: tof0, description: "camera name (the scene's): topics /tofpipe/<camera>/..."}
  scene: {default: sim/scenes/mirror_wall.yaml, description: "scene file (range intrinsics, calibration sensor noise model)"}
  table: {default: "", description: "calibration table EXR (tofpipe calibrate --out)"}
  uncalibrated: {default: false, description: "no per-pixel calibration (needs table:=)"}
  takes: {default: 1, description: "raw frames averaged per moment frame (outliers rejected)"}
  smoothing_sigma_px: {default: 0.6, description: "Gaussian smoothing of the moments [px]; 0 = off"}
  b0: {default: measured, description: "b0 measured (plan's b0 quads) or estimated (Sec. 4.3)"}
  min_signal: {default: 1.0, description: "calibration: b0 at or below this is no_signal [DN] (docs/pipeline.md Stability)"}
  method: {default: adaptive, description: "range method: naive, two_frequency, two_dirac, mese, pisarenko, adaptive"}
  adaptive_max_sparse_returns: {default: 1, description: "adaptive: sparse fits of more returns go to the MESE (1: the live default, real time at m = 4; 0: max(1, m - 2), full model selection)"}
  out_dir: {default: $(dirname)/../../build-run/output, description: "where the file writer writes"}
  every_n: {default: 30, description: "file writer: write every n-th range frame"}
  formats: {default: "exr,png,pcd", description: "file writer: comma list of exr, png, pcd, ply"}
  writer_scheduling: {default: idle, description: "file writer: idle (SCHED_IDLE: only cores the stages leave idle) or normal"}
  interval_s: {default: 1, description: "monitor: statistics interval [s]"}
nodes:
  - name: calibration
    type: calibration
    params:
      camera: $(arg camera)
      table: $(arg table)
      uncalibrated: $(arg uncalibrated)
      takes: $(arg takes)
      smoothing_sigma_px: $(arg smoothing_sigma_px)
      b0: $(arg b0)
      min_signal: $(arg min_signal)
      scene: $(arg scene)
    restart: on-failure
  - name: range
    type: range
    params:
      camera: $(arg camera)
      method: $(arg method)
      adaptive_max_sparse_returns: $(arg adaptive_max_sparse_returns)
      scene: $(arg scene)
    restart: on-failure
  - name: file_writer
    type: file_writer
    params:
      camera: $(arg camera)
      out_dir: $(arg out_dir)
      every_n: $(arg every_n)
      formats: $(arg formats)
    restart: on-failure
    # A sink off the latency path: its encoder bursts run on idle cores (SCHED_IDLE), or at nice 10
    # under writer_scheduling:=normal.
    scheduling: $(arg writer_scheduling)
    nice: 10
  - name: monitor
    type: monitor
    params:
      camera: $(arg camera)
      interval_s: $(arg interval_s)
    restart: on-failure
