// `tofpipe bench`: accuracy against speed of every range method over a suite of scenes × m ×
// base frequency × SNR, plus two-return stability maps (issue 6; docs/bench.md).
//   tofpipe bench [--suite bench/suites/full.yaml] --out DIR [--threads N] [--no-charts]
//                 [--report docs/RESULTS.md] [--quiet]
// Writes DIR/results.csv, errors.csv, stability.csv, maps/*.npy, results.json; then runs
// `python3 tools/bench/charts.py DIR` (unless --no-charts) and, with --report,
// `python3 tools/bench/report.py DIR --out FILE`. A missing python3 / matplotlib is a warning:
// the measurement stands. Exit codes: 0 ok, 1 runtime or I/O failure, 2 bad suite file or
// arguments (the message names the file, field and value).
#pragma once

namespace CLI {
class App;
}

namespace tofpipe::cli {

/// Registers `bench` on the `tofpipe` app.
void add_bench_command(CLI::App& root);

}  // namespace tofpipe::cli
