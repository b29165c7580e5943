# Google Benchmark programs (the top-level CMake adds this folder when TOFPIPE_BUILD_BENCHMARKS is ON).
# core_bench: pixels/s per range method and m via the batch API, ratio to the naive phase,
# MESE dense density samples/s. Run: build/bench/core_bench (results in docs/benchmarks.md).
tofpipe_benchmark(core_bench core_bench.cpp LIBS tofpipe::core)
tofpipe_benchmark(transport_bench transport_bench.cpp LIBS tofpipe::transport tofpipe::msgs)
tofpipe_benchmark(sim_bench sim_bench.cpp LIBS tofpipe::sim)
tofpipe_benchmark(range_bench range_bench.cpp LIBS tofpipe::range)
# `tofpipe bench`'s suite runner (tofpipe::bench_suite, its tests; docs/bench.md).
add_subdirectory(suite)
