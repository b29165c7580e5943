# nodes/: one folder per node, each an executable tofpipe_node_<type>.
#
# tofpipe_node(<type> SOURCES ... [LIBS ...]) builds tofpipe_node_<type> into <build>/bin, next to
# the `tofpipe` binary, which is where `tofpipe launch` looks for node types first
# (tools/launcher/include/tofpipe/launcher/node_lookup.hpp).
function(tofpipe_node type)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  tofpipe_executable(tofpipe_node_${type} SOURCES ${A_SOURCES} LIBS tofpipe::runtime ${A_LIBS})
  set_target_properties(tofpipe_node_${type} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                        ${PROJECT_BINARY_DIR}/bin)
  set_property(GLOBAL APPEND PROPERTY TOFPIPE_NODE_TARGETS tofpipe_node_${type})
endfunction()

file(GLOB TOFPIPE_NODE_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT TOFPIPE_NODE_DIRS)
foreach(dir ${TOFPIPE_NODE_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# `ninja tofpipe_nodes` builds every node.
get_property(TOFPIPE_ALL_NODES GLOBAL PROPERTY TOFPIPE_NODE_TARGETS)
add_custom_target(tofpipe_nodes DEPENDS ${TOFPIPE_ALL_NODES})
