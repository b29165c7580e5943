# test_talker: a synthetic MomentFrame source for transport, launcher and CLI tests (not the sim).
tofpipe_node(test_talker SOURCES main.cpp)
