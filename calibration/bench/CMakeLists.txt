# Calibration benchmarks (numbers in docs/calibration.md).
tofpipe_benchmark(calibration_bench calibration_bench.cpp LIBS tofpipe::calibration)
