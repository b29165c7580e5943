# Calibration tests: one line each.
tofpipe_test(moment_demodulator_test moment_demodulator_test.cpp LIBS tofpipe::calibration GTest::gmock)
