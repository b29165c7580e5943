# The `tofpipe` command line: launch, topic list|hz|echo, node list, doctor, moments.
# Built into <build>/bin next to the nodes, where `tofpipe launch` finds them.
find_package(CLI11 CONFIG REQUIRED)

set(TOFPIPE_CLI_SOURCES
    main.cpp
    cli_common.cpp
    launch_command.cpp
    topic_command.cpp
    node_command.cpp
    doctor_command.cpp)
set(TOFPIPE_CLI_LIBS tofpipe::launcher tofpipe::runtime tofpipe::transport tofpipe::msgs CLI11::CLI11)
# `tofpipe moments` (moments_command.cpp, on tofpipe::core) joins when its source exists.
option(TOFPIPE_CLI_MOMENTS "Build the `tofpipe moments` subcommand (needs tofpipe::core)" ON)
if(TOFPIPE_CLI_MOMENTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/moments_command.cpp)
  list(APPEND TOFPIPE_CLI_SOURCES moments_command.cpp)
  if(TARGET tofpipe::core)
    list(APPEND TOFPIPE_CLI_LIBS tofpipe::core)
  endif()
  set(TOFPIPE_CLI_HAS_MOMENTS 1)
endif()
# `tofpipe sim render|scenes` (sim_command.cpp, on tofpipe::sim).
if(TARGET tofpipe::sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_command.cpp)
  list(APPEND TOFPIPE_CLI_SOURCES sim_command.cpp)
  list(APPEND TOFPIPE_CLI_LIBS tofpipe::sim)
  set(TOFPIPE_CLI_HAS_SIM 1)
endif()
# `tofpipe calibrate` (calibrate_command.cpp, on tofpipe::calibration and tofpipe::sim).
if(TOFPIPE_CLI_HAS_SIM AND TARGET tofpipe::calibration AND
   EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_command.cpp)
  list(APPEND TOFPIPE_CLI_SOURCES calibrate_command.cpp)
  list(APPEND TOFPIPE_CLI_LIBS tofpipe::calibration tofpipe::calibration_sim_setup)
  set(TOFPIPE_CLI_HAS_CALIBRATE 1)
endif()
# `tofpipe evaluate` (evaluate_command.cpp, on tofpipe::range_evaluation: sim -> calibration -> range).
if(TARGET tofpipe::range_evaluation AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/evaluate_command.cpp)
  list(APPEND TOFPIPE_CLI_SOURCES evaluate_command.cpp)
  list(APPEND TOFPIPE_CLI_LIBS tofpipe::range_evaluation)
  set(TOFPIPE_CLI_HAS_EVALUATE 1)
endif()
# `tofpipe bench` (bench_command.cpp, on tofpipe::bench_suite from bench/suite, added after tools/).
if(TARGET tofpipe::range AND TARGET tofpipe::sim AND TARGET tofpipe::calibration AND
   EXISTS ${PROJECT_SOURCE_DIR}/bench/suite/CMakeLists.txt AND
   EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_command.cpp)
  list(APPEND TOFPIPE_CLI_SOURCES bench_command.cpp)
  list(APPEND TOFPIPE_CLI_LIBS tofpipe::bench_suite tofpipe::sim)
  set(TOFPIPE_CLI_HAS_BENCH 1)
endif()
tofpipe_executable(tofpipe SOURCES ${TOFPIPE_CLI_SOURCES} LIBS ${TOFPIPE_CLI_LIBS})
if(TOFPIPE_CLI_HAS_SIM)
  target_compile_definitions(tofpipe PRIVATE TOFPIPE_CLI_HAS_SIM=1
                                             TOFPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TOFPIPE_CLI_HAS_MOMENTS)
  target_compile_definitions(tofpipe PRIVATE TOFPIPE_CLI_HAS_MOMENTS=1)
endif()
if(TOFPIPE_CLI_HAS_CALIBRATE)
  target_compile_definitions(tofpipe PRIVATE TOFPIPE_CLI_HAS_CALIBRATE=1)
endif()
if(TOFPIPE_CLI_HAS_EVALUATE)
  target_compile_definitions(tofpipe PRIVATE TOFPIPE_CLI_HAS_EVALUATE=1)
endif()
if(TOFPIPE_CLI_HAS_BENCH)
  # (TOFPIPE_SOURCE_DIR comes with TOFPIPE_CLI_HAS_SIM, which bench needs.)
  target_compile_definitions(tofpipe PRIVATE TOFPIPE_CLI_HAS_BENCH=1)
endif()
set_target_properties(tofpipe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# `tofpipe moments` test (engineer C): the command body through a CLI::App, no main needed.
if(TOFPIPE_CLI_HAS_MOMENTS AND TOFPIPE_BUILD_TESTS)
  tofpipe_test(moments_command_test moments_command_test.cpp LIBS tofpipe::core CLI11::CLI11)
  target_sources(moments_command_test PRIVATE moments_command.cpp)
  target_compile_definitions(moments_command_test PRIVATE
    TOFPIPE_VECTORS_DIR="${PROJECT_SOURCE_DIR}/../shared/vectors")
endif()
# `tofpipe calibrate` test: the setup is seen by the target camera; the command body, no main.
if(TOFPIPE_CLI_HAS_CALIBRATE AND TOFPIPE_BUILD_TESTS)
  tofpipe_test(calibrate_command_test calibrate_command_test.cpp
    LIBS tofpipe::calibration tofpipe::calibration_sim_setup tofpipe::sim tofpipe::transport
         tofpipe::runtime CLI11::CLI11)
  target_sources(calibrate_command_test PRIVATE calibrate_command.cpp cli_common.cpp)
endif()
