# calibration: RawFrames → calibrated MomentFrames through tofpipe::calibration (issue 5,
# docs/calibration.md, docs/pipeline.md).
tofpipe_node(calibration SOURCES main.cpp LIBS tofpipe::calibration tofpipe::sim
             tofpipe::transport)
# The scene parameter (sensor noise model) resolves against the source tree like the range node's.
target_compile_definitions(tofpipe_node_calibration PRIVATE
                           TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
