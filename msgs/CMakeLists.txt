# tofpipe::msgs — every message defined once in msgs/*.msg, generated at build time into POD
# headers (build tree: <build>/generated/msgs/include/tofpipe/msgs/*.hpp) by tools/msggen.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

file(GLOB TOFPIPE_MSG_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.msg)
list(SORT TOFPIPE_MSG_FILES)
set(TOFPIPE_MSGGEN ${PROJECT_SOURCE_DIR}/tools/msggen/msggen.py)
set(TOFPIPE_MSGS_INCLUDE ${PROJECT_BINARY_DIR}/generated/msgs/include)

# CamelCase.msg -> camel_case.hpp (the generator's naming)
set(TOFPIPE_MSG_HEADERS ${TOFPIPE_MSGS_INCLUDE}/tofpipe/msgs/registry.hpp
                        ${TOFPIPE_MSGS_INCLUDE}/tofpipe/msgs/all.hpp)
foreach(msg ${TOFPIPE_MSG_FILES})
  get_filename_component(stem ${msg} NAME_WE)
  string(REGEX REPLACE "([a-z0-9])([A-Z])" "\\1_\\2" snake ${stem})
  string(TOLOWER ${snake} snake)
  list(APPEND TOFPIPE_MSG_HEADERS ${TOFPIPE_MSGS_INCLUDE}/tofpipe/msgs/${snake}.hpp)
endforeach()

# The generator rewrites only headers whose text changed (Ninja restats the outputs), so editing
# one .msg recompiles only what includes it.
add_custom_command(
  OUTPUT ${TOFPIPE_MSG_HEADERS}
  COMMAND ${Python3_EXECUTABLE} ${TOFPIPE_MSGGEN} --out ${TOFPIPE_MSGS_INCLUDE} ${TOFPIPE_MSG_FILES}
  DEPENDS ${TOFPIPE_MSGGEN} ${TOFPIPE_MSG_FILES}
  COMMENT "msggen: generating message headers"
  VERBATIM)
add_custom_target(tofpipe_msgs_generate DEPENDS ${TOFPIPE_MSG_HEADERS})

add_library(tofpipe_msgs INTERFACE)
add_library(tofpipe::msgs ALIAS tofpipe_msgs)
target_include_directories(tofpipe_msgs INTERFACE ${TOFPIPE_MSGS_INCLUDE}
                                                  ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_dependencies(tofpipe_msgs tofpipe_msgs_generate)

if(TOFPIPE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
