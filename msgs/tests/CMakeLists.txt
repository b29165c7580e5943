tofpipe_test(msgs_test msgs_test.cpp LIBS tofpipe::msgs)
add_test(NAME msggen_test COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/msggen/test_msggen.py --cxx ${CMAKE_CXX_COMPILER})
