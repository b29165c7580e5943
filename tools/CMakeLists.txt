# tools/: the `tofpipe` command line (launch, topic, node, doctor, moments) and the launcher
# library behind `tofpipe launch`. tools/msggen (the message generator) is a Python script that
# msgs/CMakeLists.txt runs directly.
add_subdirectory(launcher)
if(TARGET tofpipe::transport AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tofpipe/CMakeLists.txt)
  add_subdirectory(tofpipe)
endif()
