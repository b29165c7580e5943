# monitor: one line of live statistics per interval — fps, latency, drops, flagged pixels, range
# error against the sim's ground truth (tofpipe::range_monitor, docs/outputs.md).
tofpipe_node(monitor SOURCES main.cpp LIBS tofpipe::range_monitor)
