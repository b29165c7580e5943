# tofpipe::runtime — the node base: parameters, remapping, logging, shutdown, statistics,
# NodeStatus publishing (include/tofpipe/runtime/node.hpp).
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)

set(TOFPIPE_RUNTIME_SOURCES
    src/logging.cpp
    src/node_options.cpp
    src/parameters.cpp
    src/shutdown.cpp
    src/topic_names.cpp
    src/topic_statistics.cpp)
set(TOFPIPE_RUNTIME_LIBS spdlog::spdlog fmt::fmt)
if(TARGET tofpipe::transport)
  list(APPEND TOFPIPE_RUNTIME_SOURCES src/node.cpp)
  list(APPEND TOFPIPE_RUNTIME_LIBS tofpipe::transport tofpipe::msgs)
endif()
tofpipe_library(NAME runtime
  SOURCES ${TOFPIPE_RUNTIME_SOURCES}
  PUBLIC_LIBS ${TOFPIPE_RUNTIME_LIBS}
  PRIVATE_LIBS yaml-cpp)

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
