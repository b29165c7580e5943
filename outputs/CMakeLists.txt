# tofpipe::outputs — what leaves the pipeline for people (issue 5 §3): depth/amplitude EXR,
# colour-mapped PNG (OpenCV), PCD/PLY point clouds (PCL), the asynchronous frame file writer and
# the live range statistics of the monitor node (docs/outputs.md).
#
# Heavy headers stay in one .cpp each: OpenCV only in src/colour_png.cpp, PCL only in
# src/point_cloud_file.cpp. Both are PRIVATE to tofpipe::outputs, so no other target sees the
# Eigen/Boost include paths PCL brings; the public headers include only std, core and msgs.
find_package(Threads REQUIRED)

# PCL 1.13 (libpcl-dev): only libpcl_common and libpcl_io are linked, by file — not
# ${PCL_LIBRARIES} nor the imported targets, whose link interface lists every VTK/Qt/OpenNI
# library of the io component's optional grabbers (the shared libraries load their own needs).
# The include path is PCL's own and Eigen's (PCL's public headers need it), as -isystem on the one
# source file; /usr/include and the OpenNI paths PCLConfig adds are left out.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
set(TOFPIPE_PCL_LIBRARY_FILES)
foreach(lib pcl_io pcl_common)
  get_target_property(location ${lib} IMPORTED_LOCATION_RELEASE)
  if(NOT location)
    get_target_property(location ${lib} IMPORTED_LOCATION)
  endif()
  if(NOT location)
    message(FATAL_ERROR "outputs: PCL target ${lib} has no library file; run scripts/install-deps")
  endif()
  list(APPEND TOFPIPE_PCL_LIBRARY_FILES ${location})
endforeach()
set(TOFPIPE_PCL_INCLUDE_DIRS ${PCL_COMMON_INCLUDE_DIRS} ${PCL_IO_INCLUDE_DIRS})
list(REMOVE_DUPLICATES TOFPIPE_PCL_INCLUDE_DIRS)
list(FILTER TOFPIPE_PCL_INCLUDE_DIRS EXCLUDE REGEX "^/usr/include/?$|/ni$|/openni2$")
set(TOFPIPE_PCL_COMPILE_OPTIONS)
foreach(dir ${TOFPIPE_PCL_INCLUDE_DIRS})
  list(APPEND TOFPIPE_PCL_COMPILE_OPTIONS "-isystem${dir}")  # one word: options are de-duplicated
endforeach()

# OpenCV 4.6 (libopencv-{core,imgproc,imgcodecs}-dev): Debian puts OpenCVConfig.cmake in the
# libopencv-dev metapackage (all of OpenCV), so without it the three libraries are found directly.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
if(OpenCV_FOUND)
  set(TOFPIPE_OPENCV_LIBRARIES opencv_core opencv_imgproc opencv_imgcodecs)
else()
  find_path(TOFPIPE_OPENCV_INCLUDE_DIR opencv2/imgcodecs.hpp PATH_SUFFIXES opencv4)
  find_library(TOFPIPE_OPENCV_CORE opencv_core)
  find_library(TOFPIPE_OPENCV_IMGPROC opencv_imgproc)
  find_library(TOFPIPE_OPENCV_IMGCODECS opencv_imgcodecs)
  if(NOT TOFPIPE_OPENCV_INCLUDE_DIR OR NOT TOFPIPE_OPENCV_CORE OR NOT TOFPIPE_OPENCV_IMGPROC
     OR NOT TOFPIPE_OPENCV_IMGCODECS)
    message(FATAL_ERROR "outputs: OpenCV core/imgproc/imgcodecs not found; run scripts/install-deps "
                        "(libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev)")
  endif()
  add_library(tofpipe_opencv INTERFACE)
  target_include_directories(tofpipe_opencv SYSTEM INTERFACE ${TOFPIPE_OPENCV_INCLUDE_DIR})
  target_link_libraries(tofpipe_opencv INTERFACE ${TOFPIPE_OPENCV_IMGCODECS}
                                                 ${TOFPIPE_OPENCV_IMGPROC} ${TOFPIPE_OPENCV_CORE})
  set(TOFPIPE_OPENCV_LIBRARIES tofpipe_opencv)
endif()

# The writers: EXR, PNG, PCD/PLY and the asynchronous frame file writer (nodes/file_writer).
tofpipe_library(NAME outputs
  SOURCES
    src/colour_png.cpp
    src/depth_exr.cpp
    src/file_writer.cpp
    src/output_formats.cpp
    src/output_frame.cpp
    src/point_cloud_file.cpp
  PUBLIC_LIBS tofpipe::core tofpipe::msgs Threads::Threads
  PRIVATE_LIBS tofpipe::sim ${TOFPIPE_OPENCV_LIBRARIES} ${TOFPIPE_PCL_LIBRARY_FILES})
# PCL's headers (and Eigen's, through them) only for the one file that writes point clouds.
set_source_files_properties(src/point_cloud_file.cpp PROPERTIES
  COMPILE_OPTIONS "${TOFPIPE_PCL_COMPILE_OPTIONS}")

# The monitor node's statistics (fps, latency, drops, status shares, MAE against ground truth):
# its own small library so the monitor does not link OpenCV/PCL.
tofpipe_library(NAME range_monitor
  SOURCES
    src/range_monitor.cpp
    src/truth_ring.cpp
  PUBLIC_LIBS tofpipe::core tofpipe::msgs tofpipe::runtime)

if(TOFPIPE_BUILD_TESTS)
  # The tests read the files back with PCL's and OpenCV's own readers.
  add_library(tofpipe_outputs_test_pcl INTERFACE)
  target_include_directories(tofpipe_outputs_test_pcl SYSTEM INTERFACE ${TOFPIPE_PCL_INCLUDE_DIRS})
  target_link_libraries(tofpipe_outputs_test_pcl INTERFACE ${TOFPIPE_PCL_LIBRARY_FILES})
  add_subdirectory(tests)
endif()
if(TOFPIPE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
