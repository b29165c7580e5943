# tofpipe::sim — scenes, light transport and the physical sensor model (issue 4). No transport
# here: the sim node (nodes/sim) and `tofpipe sim render` wrap it. yaml-cpp and OpenEXR stay in
# the few .cpp files that need them; the public headers include only GLM, msgs and the std.
find_package(yaml-cpp REQUIRED)
find_package(OpenEXR REQUIRED)

file(GLOB TOFPIPE_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tofpipe_library(NAME sim
  SOURCES ${TOFPIPE_SIM_SOURCES}
  PUBLIC_LIBS tofpipe::core tofpipe::msgs
  PRIVATE_LIBS yaml-cpp OpenEXR::OpenEXR)
# The sensor's lockstep noise loops vectorise only when sqrt and floor need not set errno and FP
# exceptions need not be kept exact (their arguments there are never negative or NaN); neither
# option reorders arithmetic, so the results are the same correctly rounded values.
set_source_files_properties(src/sensor_sample.cpp PROPERTIES COMPILE_OPTIONS
  "-fno-math-errno;-fno-trapping-math")

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
