# tofpipe::core — the numeric core. Depends on nothing but the standard library (and GLM where
# geometry is needed). No transport, OpenCV, PCL or Eigen here.
file(GLOB TOFPIPE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tofpipe_library(NAME core SOURCES ${TOFPIPE_CORE_SOURCES})
# The adaptive screen's pixel loop vectorizes only when sqrtf need not set errno (nothing in the
# core reads errno; the loop's arguments are sums of squares, never negative). The flag covers the
# whole file: a libm call added there must not rely on errno.
set_source_files_properties(src/adaptive_screen.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
