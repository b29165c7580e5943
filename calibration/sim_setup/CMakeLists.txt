# tofpipe::calibration_sim_setup — the calibration setup of seed 000 Sec. 4.2 / Fig. 4 in the
# simulator (the target camera put into sim/scenes/calibration.yaml's synthetic-Dirac setup) and
# its takes rendered and demodulated: the one recording path of `tofpipe calibrate`,
# `tofpipe evaluate` (tofpipe::range_evaluation) and `tofpipe bench` (tofpipe::bench_suite).
# Apart from tofpipe::calibration so that the calibration node's library does not link the sim.
tofpipe_library(NAME calibration_sim_setup
  SOURCES src/sim_setup.cpp
  PUBLIC_LIBS tofpipe::calibration tofpipe::sim
  PRIVATE_LIBS fmt::fmt)
