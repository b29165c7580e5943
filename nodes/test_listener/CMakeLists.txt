# test_listener: subscribes to MomentFrames, checks their payload pattern and reports statistics.
tofpipe_node(test_listener SOURCES main.cpp)
