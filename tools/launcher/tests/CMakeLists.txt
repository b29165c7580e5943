tofpipe_test(launcher_launch_file_test launch_file_test.cpp LIBS tofpipe::launcher)
