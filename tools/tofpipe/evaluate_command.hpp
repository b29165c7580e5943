// `tofpipe evaluate`: accuracy of the range methods against the simulator's ground truth, in
// process (sim → calibration → range, no transport; tofpipe/range/evaluation.hpp, docs/range.md).
//   tofpipe evaluate SCENE [--method all|naive|two_frequency|two_dirac|mese|pisarenko|adaptive]
//                          [--m M] [--frequency-mhz F] [--frames N] [--takes T] [--width W]
//                          [--height H] [--calibration-takes N] [--threads N] [--noise-sigma S]
//                          [--no-shot-noise] [--json FILE]
// Prints one table (MAE, median, RMSE, shares within 1/2/5 cm, outliers > 10 cm, flagged) per
// method on all scene pixels and on the multipath pixels. Exit codes: 0 ok, 1 runtime or I/O
// failure, 2 bad scene or arguments.
#pragma once

namespace CLI {
class App;
}

namespace tofpipe::cli {

/// Registers `evaluate` on the `tofpipe` app.
void add_evaluate_command(CLI::App& root);

}  // namespace tofpipe::cli
