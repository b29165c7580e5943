# Statistics of one topic of one node over the last reporting window (part of NodeStatus).
version 1

const uint8 DIRECTION_SUBSCRIBE = 0
const uint8 DIRECTION_PUBLISH = 1

char[100] topic           # topic name, e.g. "/camera0/moments"
uint8 direction           # DIRECTION_SUBSCRIBE or DIRECTION_PUBLISH
float64 rate_hz           # message rate over the window [Hz]
float64 latency_p50_ms    # median of (receive time - header.stamp_capture_ns) [ms]
float64 latency_p99_ms    # 99th percentile of the same [ms]
uint64 messages           # messages since start
uint64 drops              # messages lost since start, from header.sequence gaps
