# Compile settings shared by every tofpipe target.
# Our own code: -Wall -Wextra -Werror. Third-party headers come in through imported
# targets, whose include directories CMake marks SYSTEM, so their warnings stay out.

add_library(tofpipe_compile_options INTERFACE)
target_compile_options(tofpipe_compile_options INTERFACE -Wall -Wextra -Werror)
if(TOFPIPE_NATIVE_ARCH)
  target_compile_options(tofpipe_compile_options INTERFACE -march=native)
endif()
if(TOFPIPE_SANITIZE)
  target_compile_options(tofpipe_compile_options INTERFACE
    -fsanitize=${TOFPIPE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(tofpipe_compile_options INTERFACE -fsanitize=${TOFPIPE_SANITIZE})
  # GCC 12's flow-based warnings misfire on instrumented code (std::regex "may be used
  # uninitialized", array bounds in loops the sanitizer's checks keep from being folded). The
  # Release build keeps them as errors; here they stay visible as warnings.
  target_compile_options(tofpipe_compile_options INTERFACE
    -Wno-error=maybe-uninitialized -Wno-error=array-bounds -Wno-error=stringop-overflow)
endif()

# tofpipe_library(NAME <name> SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
#   Static library tofpipe_<name> with alias tofpipe::<name>; headers in <dir>/include.
function(tofpipe_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(tofpipe_${A_NAME} STATIC ${A_SOURCES})
  add_library(tofpipe::${A_NAME} ALIAS tofpipe_${A_NAME})
  target_include_directories(tofpipe_${A_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(tofpipe_${A_NAME} PUBLIC ${A_PUBLIC_LIBS} PRIVATE tofpipe_compile_options ${A_PRIVATE_LIBS})
  set_target_properties(tofpipe_${A_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# tofpipe_executable(<name> SOURCES ... LIBS ...)
function(tofpipe_executable name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE tofpipe_compile_options ${A_LIBS})
endfunction()

# tofpipe_test(<name> <source> [LIBS ...] [LABELS ...] [TIMEOUT s] [RUN_SERIAL])
#   One CMake line per test: a GoogleTest binary registered with ctest.
#   Tests that need iox-roudi carry the label "roudi" and RUN_SERIAL (one RouDi per host).
function(tofpipe_test name source)
  if(NOT TOFPIPE_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "RUN_SERIAL" "TIMEOUT" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tofpipe_compile_options GTest::gtest GTest::gtest_main ${A_LIBS})
  target_compile_definitions(${name} PRIVATE
    TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TOFPIPE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${A_TIMEOUT} LABELS "${A_LABELS}")
  if(A_RUN_SERIAL)
    set_tests_properties(${name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endfunction()

# tofpipe_benchmark(<name> <source> [LIBS ...])
function(tofpipe_benchmark name source)
  if(NOT TOFPIPE_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(A "" "" "LIBS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tofpipe_compile_options benchmark::benchmark ${A_LIBS})
endfunction()
