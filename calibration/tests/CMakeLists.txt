# Calibration tests: one line each.
tofpipe_test(moment_demodulator_test moment_demodulator_test.cpp LIBS tofpipe::calibration GTest::gmock)
tofpipe_test(take_averager_test take_averager_test.cpp LIBS tofpipe::calibration)
tofpipe_test(gaussian_smoothing_test gaussian_smoothing_test.cpp LIBS tofpipe::calibration)
tofpipe_test(calibration_table_test calibration_table_test.cpp LIBS tofpipe::calibration OpenEXR::OpenEXR GTest::gmock)
tofpipe_test(calibration_pipeline_test calibration_pipeline_test.cpp LIBS tofpipe::calibration GTest::gmock)
tofpipe_test(sim_round_trip_test sim_round_trip_test.cpp LIBS tofpipe::calibration tofpipe::sim)
tofpipe_test(fast_bias_test fast_bias_test.cpp LIBS tofpipe::calibration)
tofpipe_test(no_signal_test no_signal_test.cpp LIBS tofpipe::calibration)
