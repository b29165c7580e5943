# tofpipe::bench_suite — `tofpipe bench` (issue 6, docs/bench.md): the suite file loader, the
# runner (sim -> calibration -> range per configuration, speed, stability maps) and the writers
# of results.csv / errors.csv / stability.csv / maps/*.npy / results.json.
find_package(yaml-cpp REQUIRED)

tofpipe_library(NAME bench_suite
  SOURCES src/suite.cpp src/metrics.cpp src/capture.cpp src/runner.cpp src/stability.cpp
          src/writers.cpp
  PUBLIC_LIBS tofpipe::core
  PRIVATE_LIBS tofpipe::range tofpipe::range_evaluation tofpipe::calibration
               tofpipe::calibration_sim_setup tofpipe::sim tofpipe::msgs yaml-cpp)
target_compile_definitions(tofpipe_bench_suite PRIVATE TOFPIPE_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
