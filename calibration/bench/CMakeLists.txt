# Calibration benchmarks (numbers in docs/calibration.md).
tofpipe_benchmark(calibration_bench calibration_bench.cpp LIBS tofpipe::calibration tofpipe::sim)
target_compile_definitions(calibration_bench PRIVATE TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
