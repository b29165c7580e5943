# tofpipe::launcher — launch files (YAML, includes, substitution), node lookup, process
# supervision. A library so the `tofpipe` CLI and the tests share it; nodes never link it.
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)

tofpipe_library(NAME launcher
  SOURCES
    src/child_process.cpp
    src/launch_file.cpp
    src/node_lookup.cpp
    src/substitution.cpp
    src/supervisor.cpp
  PUBLIC_LIBS tofpipe::runtime fmt::fmt
  PRIVATE_LIBS yaml-cpp)

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
