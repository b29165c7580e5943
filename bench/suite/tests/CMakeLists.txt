# bench suite tests: one line each. bench_regression_test runs `tofpipe bench` on the CI suite
# and checks bench/suites/ci_thresholds.yaml (accuracy only, never timings).
tofpipe_test(bench_suite_loader_test suite_loader_test.cpp LIBS tofpipe::bench_suite)
tofpipe_test(bench_metrics_test metrics_test.cpp LIBS tofpipe::bench_suite)
tofpipe_test(bench_regression_test regression_test.cpp LIBS tofpipe::bench_suite yaml-cpp TIMEOUT 600)
