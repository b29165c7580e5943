# tofpipe::core — the numeric core. Depends on nothing but the standard library (and GLM where
# geometry is needed). No transport, OpenCV, PCL or Eigen here.
file(GLOB TOFPIPE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tofpipe_library(NAME core SOURCES ${TOFPIPE_CORE_SOURCES})

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
