# tofpipe::transport — zero-copy pub/sub over Eclipse iceoryx 2.0 shared memory. iceoryx headers
# are used only in src/ (pimpl), so the public headers stay light.
find_package(iceoryx_posh CONFIG REQUIRED)
find_package(iceoryx_hoofs CONFIG REQUIRED)

tofpipe_library(NAME transport
  SOURCES src/roudi.cpp src/roudi_config.cpp src/runtime.cpp src/topic.cpp src/publisher.cpp
          src/subscriber.cpp src/untyped_subscriber.cpp src/discovery.cpp src/shared_memory.cpp
          src/live_mempools.cpp
  PUBLIC_LIBS tofpipe::msgs
  PRIVATE_LIBS iceoryx_posh::iceoryx_posh iceoryx_hoofs::iceoryx_hoofs)
target_compile_definitions(tofpipe_transport PRIVATE
  TOFPIPE_DEFAULT_ROUDI_CONFIG="${PROJECT_SOURCE_DIR}/config/roudi.toml")

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
