# tofpipe::runtime — the node base: parameters, remapping, logging, shutdown, statistics,
# NodeStatus publishing (include/tofpipe/runtime/node.hpp).
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)

tofpipe_library(NAME runtime
  SOURCES
    src/logging.cpp
    src/node.cpp
    src/node_options.cpp
    src/parameters.cpp
    src/shutdown.cpp
    src/topic_names.cpp
    src/topic_statistics.cpp
  PUBLIC_LIBS tofpipe::transport tofpipe::msgs spdlog::spdlog fmt::fmt
  PRIVATE_LIBS yaml-cpp)

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
