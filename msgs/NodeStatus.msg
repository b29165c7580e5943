# Diagnostics of one node, published periodically on "/tofpipe/status/<node name>" (or as the
# runtime chooses) and shown by `tofpipe node list`.
version 1

const uint32 MAX_TOPICS_PER_NODE = 16

const uint8 STATE_STARTING = 0
const uint8 STATE_RUNNING = 1
const uint8 STATE_STOPPING = 2
const uint8 STATE_ERROR = 3

Header header                                # stamp_capture_ns = time of this report [ns]
char[64] node_name                           # the node's name from the launch file
int32 pid                                    # process id
uint8 state                                  # STATE_*
uint32 topic_count                           # valid entries of topics
TopicStatistics[MAX_TOPICS_PER_NODE] topics  # per-topic rate, latency, drops
char[256] message                            # last warning/error or "ok"
