# Multi-process integration tests of the launcher and the CLI. They run the built `tofpipe` and
# node executables from <build>/bin. Tests that need iox-roudi carry the label "roudi" and run
# serially (one RouDi per host); their fixture starts RouDi if none runs and stops what it started.
if(NOT TOFPIPE_BUILD_TESTS OR NOT TARGET tofpipe)
  return()
endif()

tofpipe_test(launch_errors_test launch_errors_test.cpp LIBS tofpipe::launcher TIMEOUT 120)
tofpipe_test(launch_graph_test launch_graph_test.cpp
  LIBS tofpipe::launcher tofpipe::transport LABELS roudi RUN_SERIAL TIMEOUT 180)
foreach(test launch_errors_test launch_graph_test)
  add_dependencies(${test} tofpipe tofpipe_nodes)
endforeach()
if(TARGET tofpipe_node_sim)
  tofpipe_test(sim_node_test sim_node_test.cpp
    LIBS tofpipe::launcher tofpipe::transport tofpipe::sim LABELS roudi RUN_SERIAL TIMEOUT 180)
  add_dependencies(sim_node_test tofpipe tofpipe_node_sim)
endif()
if(TARGET tofpipe_node_sim AND TARGET tofpipe_node_calibration)
  tofpipe_test(sim_pipeline_test sim_pipeline_test.cpp
    LIBS tofpipe::launcher tofpipe::transport tofpipe::core LABELS roudi RUN_SERIAL TIMEOUT 120)
  add_dependencies(sim_pipeline_test tofpipe tofpipe_nodes)
endif()
if(TARGET tofpipe_node_file_writer AND TARGET tofpipe_node_monitor)
  tofpipe_test(outputs_nodes_test outputs_nodes_test.cpp
    LIBS tofpipe::launcher tofpipe::transport tofpipe::sim LABELS roudi RUN_SERIAL TIMEOUT 120)
  add_dependencies(outputs_nodes_test tofpipe tofpipe_node_file_writer tofpipe_node_monitor)
endif()
# Issue 5 "Stability": sim → calibration → every range method → files, in process (no RouDi).
tofpipe_test(stability_test stability_test.cpp
  LIBS tofpipe::sim tofpipe::calibration tofpipe::range tofpipe::outputs tofpipe_outputs_test_pcl)
