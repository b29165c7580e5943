# What every camera captures in each frame of a plan cycle: devices x frames x quads, with
# per-quad light/sensor frequency, phase, amplitude and exposure slot (seed 002, Secs. 3-5:
# distinct or orthogonal frequencies cancel multi-camera interference, Eqs. 9-10).
# Entry (device d, frame f, quad q) = quads[(d * Limits.MAX_FRAMES_PER_PLAN + f) * Limits.MAX_QUADS + q].
version 1

Header header                                 # sequence = plan revision; capture_plan_id = plan_id
uint32 plan_id                                # id frames refer to in header.capture_plan_id
uint32 device_count                           # <= Limits.MAX_DEVICES
uint32 frames_per_cycle                       # <= Limits.MAX_FRAMES_PER_PLAN
uint32 quads_per_frame                        # <= Limits.MAX_QUADS
float64 frame_period_s                        # time between frame starts [s]
float64 slot_duration_s                       # length of one exposure slot [s]
uint32[Limits.MAX_DEVICES] device_ids         # sensor ids of the devices in order
QuadSettings[Limits.MAX_DEVICES * Limits.MAX_FRAMES_PER_PLAN * Limits.MAX_QUADS] quads
