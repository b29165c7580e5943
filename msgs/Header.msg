# Common header: the first field (named `header`) of every frame-like message, so the runtime can
# compute latency from the capture stamp and drops from sequence gaps without knowing the type.
# All stamps are CLOCK_MONOTONIC (same clock in every process of a host, never jumps).
version 1

uint64 stamp_capture_ns  # when the light was captured (mid-exposure of the first quad) [ns]
uint64 stamp_publish_ns  # when the frame was published; set by Publisher::publish [ns]
uint64 sequence          # frame counter of the producing sensor/node, +1 per frame; gaps = drops
uint32 sensor_id         # which camera (device index of the capture plan)
uint32 capture_plan_id   # the CapturePlan this frame was taken with (0 = none)
char[64] frame_id        # coordinate frame of the data, e.g. "camera0_optical" (REP-103 optical)
