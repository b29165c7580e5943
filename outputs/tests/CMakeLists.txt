# outputs tests: one line each.
tofpipe_test(output_frame_test output_frame_test.cpp LIBS tofpipe::outputs)
tofpipe_test(depth_exr_test depth_exr_test.cpp LIBS tofpipe::outputs tofpipe::sim)
tofpipe_test(colour_png_test colour_png_test.cpp LIBS tofpipe::outputs ${TOFPIPE_OPENCV_LIBRARIES})
tofpipe_test(point_cloud_file_test point_cloud_file_test.cpp LIBS tofpipe::outputs tofpipe_outputs_test_pcl)
tofpipe_test(file_writer_test file_writer_test.cpp LIBS tofpipe::outputs tofpipe::sim ${TOFPIPE_OPENCV_LIBRARIES} tofpipe_outputs_test_pcl)
tofpipe_test(range_monitor_test range_monitor_test.cpp LIBS tofpipe::range_monitor)
