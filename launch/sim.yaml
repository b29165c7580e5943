# Issue 5's pipeline on the simulator, one process per stage (docs/pipeline.md):
#   sim → /tofpipe/<camera>/raw → calibration → /moments → range → /range, /points
#       → file_writer (EXR/PNG/point clouds under out_dir), monitor (fps, latency, drops, MAE)
# Record the calibration table of the scene's camera once (same scene and plan), then launch:
#   build-run/bin/tofpipe calibrate --scene sim/scenes/mirror_wall.yaml \
#       --out build-run/calibration/mirror_wall.exr
#   tofpipe launch launch/sim.yaml --duration 20 --stats 1
#   tofpipe launch launch/sim.yaml method:=mese takes:=4        (another method, averaging)
#   tofpipe launch launch/sim.yaml table:= uncalibrated:=true   (no per-pixel calibration)
# The fixed pattern belongs to the device (sensor.fpn_seed / sensor_id), not to seed:=, so one
# table serves every noise seed.
args:
  scene: {default: sim/scenes/mirror_wall.yaml, description: "scene file (sim/scenes/*.yaml)"}
  camera: {default: tof0, description: "camera name in the scene (topics /tofpipe/<camera>/...)"}
  table: {default: $(dirname)/../build-run/calibration/mirror_wall.exr, description: "calibration table (tofpipe calibrate --scene SCENE --out TABLE)"}
  uncalibrated: {default: false, description: "no per-pixel calibration (needs table:=)"}
  seed: {default: -1, description: "sim seed; -1 = the scene's render.seed (calibrate with the same)"}
  rate: {default: 0, description: "frame rate [Hz]; 0 = the scene's capture frame rate"}
  realtime: {default: true, description: "sleep to the rate (false: as fast as possible)"}
  threads: {default: 2, description: "sim: frames filled in parallel"}
  sim_nice: {default: 10, description: "sim: nice value of the frame workers: the camera stand-in yields the cores to the pipeline (0: normal priority)"}
  sim_scheduling: {default: idle, description: "sim: frame workers' policy: idle (SCHED_IDLE, only cores the pipeline leaves idle) or normal (at sim_nice)"}
  plan_topic: {default: /tofpipe/capture_plan, description: "CapturePlan topic the sim follows"}
  # The capture plan (replaces the scene camera's capture: block; 0 / -1 / "" = the scene's). Record
  # the table with the same: tofpipe calibrate ... --order 3 --base-frequency-hz 23e6.
  base_frequency_hz: {default: 0, description: "sim: base frequency f [Hz] (0 = the scene's)"}
  order: {default: -1, description: "sim: harmonics 1..m (-1 = the scene's)"}
  exposure_s: {default: 0, description: "sim: exposure per quad [s] (0 = the scene's)"}
  zeroth_moment: {default: "", description: "sim: low_frequency | unmodulated | estimated (empty = the scene's)"}
  phase_scheme: {default: "", description: "sim: single | harmonic_cancellation | arccos (empty = the scene's)"}
  phase_steps: {default: 0, description: "sim: sub-exposures of the phase scheme (0 = the scene's)"}
  takes: {default: 1, description: "calibration: raw frames averaged per moment frame"}
  smoothing_sigma_px: {default: 0.6, description: "calibration: Gaussian smoothing [px]; 0 = off"}
  b0: {default: measured, description: "calibration: b0 measured or estimated"}
  method: {default: adaptive, description: "range: naive, two_frequency, two_dirac, mese, pisarenko, adaptive"}
  adaptive_max_sparse_returns: {default: 1, description: "range, adaptive: sparse fits of more returns go to the MESE. 1 (live default): single-return fits only, real time at m = 4 (those pixels get the MESE); 0: max(1, m - 2), the full model selection (two-return fits at m = 4: about 6 fps on 2 cores). Same at m = 3"}
  out_dir: {default: $(dirname)/../build-run/output/mirror_wall, description: "file writer output folder"}
  every_n: {default: 30, description: "file writer: every n-th range frame"}
  formats: {default: "exr,png,pcd", description: "file writer: comma list of exr, png, pcd, ply"}
  writer_scheduling: {default: idle, description: "file writer: idle (SCHED_IDLE: only cores the stages leave idle) or normal"}
  interval_s: {default: 1, description: "monitor: statistics interval [s]"}
include:
  - file: include/pipeline.yaml
nodes:
  - name: sim
    type: sim
    params:
      scene: $(arg scene)
      camera: $(arg camera)
      seed: $(arg seed)
      rate: $(arg rate)
      realtime: $(arg realtime)
      threads: $(arg threads)
      worker_nice: $(arg sim_nice)
      worker_scheduling: $(arg sim_scheduling)
      plan_topic: $(arg plan_topic)
      base_frequency_hz: $(arg base_frequency_hz)
      order: $(arg order)
      exposure_s: $(arg exposure_s)
      zeroth_moment: $(arg zeroth_moment)
      phase_scheme: $(arg phase_scheme)
      phase_steps: $(arg phase_steps)
    restart: on-failure
