# Core tests: one line each. Known-answer vectors come from ../shared/vectors (see TOFPIPE_VECTORS_DIR).
get_filename_component(TOFPIPE_VECTORS_DIR ${PROJECT_SOURCE_DIR}/../shared/vectors ABSOLUTE)
add_compile_definitions(TOFPIPE_VECTORS_DIR="${TOFPIPE_VECTORS_DIR}")
tofpipe_test(baselines_test baselines_test.cpp LIBS tofpipe::core)
tofpipe_test(toeplitz_test toeplitz_test.cpp LIBS tofpipe::core)
tofpipe_test(polynomial_test polynomial_test.cpp LIBS tofpipe::core)
tofpipe_test(doppler_test doppler_test.cpp LIBS tofpipe::core)
tofpipe_test(batch_test batch_test.cpp LIBS tofpipe::core)
tofpipe_test(pisarenko_test pisarenko_test.cpp LIBS tofpipe::core)
