# range: MomentFrames → RangeFrames + organised point clouds (tofpipe::range, docs/range.md).
tofpipe_node(range SOURCES main.cpp LIBS tofpipe::range tofpipe::sim tofpipe::transport)
# Default scene paths resolve against the source tree when not found from the working directory.
target_compile_definitions(tofpipe_node_range PRIVATE TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
