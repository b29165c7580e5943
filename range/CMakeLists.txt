# tofpipe::range — MomentFrames → RangeFrames and organised point clouds (issue 5 §2): a thin,
# multithreaded layer over core::BatchSolver (naive, two_frequency, two_dirac, MESE, Pisarenko,
# adaptive), the Karlsson–Georgiou confidence and range interval, and the MESE transient as EXR.
# tofpipe::range_evaluation — the accuracy evaluation sim → calibration → range against the
# simulator's ground truth (`tofpipe evaluate`, docs/range.md).
find_package(OpenEXR REQUIRED)
find_package(Threads REQUIRED)

tofpipe_library(NAME range
  SOURCES src/range_pipeline.cpp src/transient_exr.cpp
  PUBLIC_LIBS tofpipe::core tofpipe::msgs Threads::Threads
  PRIVATE_LIBS OpenEXR::OpenEXR)

tofpipe_library(NAME range_evaluation
  SOURCES src/evaluation.cpp
  PUBLIC_LIBS tofpipe::range
  PRIVATE_LIBS tofpipe::calibration tofpipe::calibration_sim_setup tofpipe::sim)
target_compile_definitions(tofpipe_range_evaluation PRIVATE TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
