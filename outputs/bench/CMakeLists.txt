# Outputs benchmarks (numbers in docs/outputs.md).
tofpipe_benchmark(outputs_bench outputs_bench.cpp LIBS tofpipe::outputs tofpipe::range_monitor)
