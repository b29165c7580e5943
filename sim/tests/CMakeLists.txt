# Tests of tofpipe::sim, one line each (each names the equation it checks in its file comment).
tofpipe_test(capture_plan_test capture_plan_test.cpp LIBS tofpipe::sim)
tofpipe_test(exr_image_test exr_image_test.cpp LIBS tofpipe::sim)
tofpipe_test(simulator_test simulator_test.cpp LIBS tofpipe::sim)
tofpipe_test(transient_binning_test transient_binning_test.cpp LIBS tofpipe::sim)
tofpipe_test(renderer_test renderer_test.cpp LIBS tofpipe::sim)
tofpipe_test(transient_cube_test transient_cube_test.cpp LIBS tofpipe::sim)
