# tools/bench: the charts and docs/RESULTS.md of `tofpipe bench` (Python 3 + numpy + matplotlib,
# Debian python3-numpy python3-matplotlib from scripts/install-deps). Not built; tested only.
if(TOFPIPE_BUILD_TESTS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  # The test runs under the first Python that has numpy and matplotlib: the one CMake found, else
  # Debian's /usr/bin/python3 (a pyenv or virtualenv python3 on PATH does not see the Debian
  # packages). If none has them the test still runs and fails, saying what to install.
  set(TOFPIPE_BENCH_PYTHON ${Python3_EXECUTABLE})
  foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
    if(EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c "import numpy, matplotlib"
                      RESULT_VARIABLE tofpipe_bench_python_rc OUTPUT_QUIET ERROR_QUIET)
      if(tofpipe_bench_python_rc EQUAL 0)
        set(TOFPIPE_BENCH_PYTHON ${candidate})
        break()
      endif()
    endif()
  endforeach()
  add_test(NAME bench_charts_test COMMAND ${TOFPIPE_BENCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_charts.py)
endif()
