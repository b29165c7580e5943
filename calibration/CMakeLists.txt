# tofpipe::calibration — RawFrames → calibrated MomentFrames (issue 5, seed 000 Secs. 4.1–4.3, 6):
# least-squares demodulation of the quads, outlier-take rejection and averaging, per-pixel
# calibration table (EXR), masked Gaussian smoothing, biasing and per-pixel status. OpenEXR stays
# in src/calibration_table_io.cpp; the public headers include only core, msgs and the std.
find_package(OpenEXR REQUIRED)
find_package(fmt REQUIRED)

file(GLOB TOFPIPE_CALIBRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tofpipe_library(NAME calibration
  SOURCES ${TOFPIPE_CALIBRATION_SOURCES}
  PUBLIC_LIBS tofpipe::core tofpipe::msgs
  PRIVATE_LIBS OpenEXR::OpenEXR fmt::fmt)

# The calibration setup in the simulator (tofpipe calibrate / evaluate / bench); sim/ comes first.
if(TARGET tofpipe::sim)
  add_subdirectory(sim_setup)
endif()

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(TOFPIPE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
