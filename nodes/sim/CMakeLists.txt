# sim: the simulator node — a scene through tofpipe::sim (renderer + sensor model) published as
# RawFrames and GroundTruth, following the CapturePlan topic (docs/sim-node.md).
tofpipe_node(sim SOURCES main.cpp LIBS tofpipe::sim tofpipe::transport)
# Default scene paths resolve against the source tree when not found from the working directory.
target_compile_definitions(tofpipe_node_sim PRIVATE TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tofpipe_test(frame_workers_test frame_workers_test.cpp)
