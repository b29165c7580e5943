# The sim node alone: a simulated ToF camera publishing RawFrames and GroundTruth on
# /tofpipe/<camera>/raw and /tofpipe/<camera>/ground_truth (docs/sim-node.md).
#   tofpipe launch launch/sim_raw.yaml --duration 10 --stats 1          # mirror wall, 30 fps
#   tofpipe launch launch/sim_raw.yaml scene:=sim/scenes/corner.yaml seed:=7 rate:=15
#   tofpipe launch launch/sim_raw.yaml realtime:=false                   # as fast as possible
#   tofpipe topic hz /tofpipe/tof0/raw        tofpipe node list         (in another terminal)
args:
  scene: {default: sim/scenes/mirror_wall.yaml, description: "scene file (sim/scenes/*.yaml)"}
  camera: {default: "0", description: "camera of the scene: index or name"}
  rate: {default: 0, description: "frame rate [Hz]; 0 = the scene's capture frame rate"}
  seed: {default: -1, description: "random seed; -1 = the scene's render.seed"}
  realtime: {default: true, description: "sleep to the rate (false: as fast as possible)"}
  loop: {default: true, description: "wrap the scene time at the scene's duration_s"}
  frames: {default: 0, description: "stop after this many frames (0: until stopped)"}
  plan_topic: {default: /tofpipe/capture_plan, description: "CapturePlan topic to follow"}
  threads: {default: 2, description: "frames filled in parallel (one Simulator each)"}
  sim_nice: {default: 10, description: "nice value of the frame workers: the camera stand-in yields the cores to the pipeline (0: normal priority)"}
  sim_scheduling: {default: idle, description: "frame workers' policy: idle (SCHED_IDLE, only cores the pipeline leaves idle) or normal (at sim_nice)"}
  # The capture plan of the launch file (replaces the scene camera's capture: block; 0 / -1 / ""
  # keep the scene's value). A CapturePlan on plan_topic overrides it while running.
  base_frequency_hz: {default: 0, description: "base frequency f [Hz] (0 = the scene's)"}
  order: {default: -1, description: "harmonics 1..m (-1 = the scene's)"}
  exposure_s: {default: 0, description: "exposure per quad [s] (0 = the scene's)"}
  zeroth_moment: {default: "", description: "low_frequency | unmodulated | estimated (empty = the scene's)"}
  phase_scheme: {default: "", description: "single | harmonic_cancellation | arccos (empty = the scene's)"}
  phase_steps: {default: 0, description: "sub-exposures of the phase scheme (0 = the scene's)"}
nodes:
  - name: sim
    type: sim
    params:
      scene: $(arg scene)
      camera: $(arg camera)
      rate: $(arg rate)
      seed: $(arg seed)
      realtime: $(arg realtime)
      loop: $(arg loop)
      frames: $(arg frames)
      plan_topic: $(arg plan_topic)
      threads: $(arg threads)
      worker_nice: $(arg sim_nice)
      worker_scheduling: $(arg sim_scheduling)
      base_frequency_hz: $(arg base_frequency_hz)
      order: $(arg order)
      exposure_s: $(arg exposure_s)
      zeroth_moment: $(arg zeroth_moment)
      phase_scheme: $(arg phase_scheme)
      phase_steps: $(arg phase_steps)
    restart: never
