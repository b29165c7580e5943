# tools/: the `tofpipe` command line (launch, topic, node, doctor, moments) and the launcher
# library behind `tofpipe launch`. tools/msggen (the message generator) is a Python script that
# msgs/CMakeLists.txt runs directly.
add_subdirectory(launcher)
add_subdirectory(tofpipe)
add_subdirectory(bench)
