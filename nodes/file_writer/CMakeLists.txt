# file_writer: every n-th RangeFrame (+ PointCloud) of /tofpipe/<camera>/ as EXR, PNG, PCD, PLY
# files (tofpipe::outputs, docs/outputs.md).
tofpipe_node(file_writer SOURCES main.cpp LIBS tofpipe::outputs)
