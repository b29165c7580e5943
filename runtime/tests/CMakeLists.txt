tofpipe_test(runtime_parameters_test parameters_test.cpp LIBS tofpipe::runtime)
tofpipe_test(runtime_node_options_test node_options_test.cpp LIBS tofpipe::runtime)
tofpipe_test(runtime_topic_statistics_test topic_statistics_test.cpp LIBS tofpipe::runtime)
tofpipe_test(runtime_shutdown_test shutdown_test.cpp LIBS tofpipe::runtime)
