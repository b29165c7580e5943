# tofpipe: real-time pipeline for AMCW time-of-flight cameras.
# One CMake project, built with Ninja. See README.md for the two set-up commands.
cmake_minimum_required(VERSION 3.25)
project(tofpipe VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ---- Options (all prefixed TOFPIPE_) ----------------------------------------
option(TOFPIPE_BUILD_TESTS "Build the GoogleTest suite and register it with ctest" ON)
option(TOFPIPE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(TOFPIPE_NATIVE_ARCH "Compile for the host CPU (-march=native); the pipeline runs where it is built" ON)
set(TOFPIPE_SANITIZE "" CACHE STRING "Sanitizers: '' | address,undefined | thread")
set_property(CACHE TOFPIPE_SANITIZE PROPERTY STRINGS "" "address,undefined" "address" "undefined" "thread")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TofpipeCompile)

if(TOFPIPE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(TOFPIPE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# ---- The node graph, bottom up ----------------------------------------------
# core/      numeric core (no transport, no OpenCV/PCL): tofpipe::core
# msgs/      message definitions -> generated POD headers: tofpipe::msgs
# transport/ iceoryx zero-copy pub/sub: tofpipe::transport
# runtime/   node base (params, logging, stats, shutdown): tofpipe::runtime
# sim/       scenes, light transport, sensor model: tofpipe::sim
# nodes/     one folder per node (an executable each)
# tools/     the `tofpipe` command line (launch, topic, node, doctor, moments)
# bench/     Google Benchmark programs
# tests/     multi-process integration tests
foreach(dir core msgs sim calibration range outputs transport runtime nodes tools bench tests)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
