# calibration: RawFrames → calibrated MomentFrames through tofpipe::calibration (issue 5,
# docs/calibration.md, docs/pipeline.md).
tofpipe_node(calibration SOURCES main.cpp LIBS tofpipe::calibration tofpipe::transport)
