# Range tests: one line each.
tofpipe_test(range_pipeline_test range_pipeline_test.cpp LIBS tofpipe::range)
tofpipe_test(range_evaluation_test evaluation_test.cpp LIBS tofpipe::range_evaluation)
tofpipe_test(transient_exr_test transient_exr_test.cpp LIBS tofpipe::range OpenEXR::OpenEXR)
