tofpipe_test(launcher_launch_file_test launch_file_test.cpp LIBS tofpipe::launcher)
tofpipe_test(launcher_supervisor_test supervisor_test.cpp LIBS tofpipe::launcher TIMEOUT 120)
