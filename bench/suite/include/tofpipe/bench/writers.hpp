// The output files of `tofpipe bench` in DIR (the contract with tools/bench/charts.py and
// report.py; docs/bench.md "Output files"): results.csv, errors.csv, stability.csv,
// maps/*.npy (NumPy v1.0, C order) and results.json. CSV: header row, comma separated, '.'
// decimal, empty field = not applicable; lengths [m], times [s], frequencies [Hz].
#pragma once

#include <string>

#include "tofpipe/bench/runner.hpp"

namespace tofpipe::bench {

struct RunMeta {
  std::string suite, date_utc, git_commit, host, cpu_model, build_type;
  unsigned cores = 0;
};

/// date (UTC ISO 8601), git commit of `source_dir` (or "unknown"), host name, CPU model, cores,
/// build type (the compile definition TOFPIPE_BUILD_TYPE).
RunMeta collect_meta(const Suite& suite, const std::string& source_dir);

std::string results_csv(const SuiteResult& result);
std::string errors_csv(const SuiteResult& result);
std::string stability_csv(const SuiteResult& result);
std::string results_json(const SuiteResult& result, const RunMeta& meta);
/// NumPy .npy v1.0 bytes of a uint8 or float32 H×W map.
std::string npy(const PixelMap& map);

/// Writes every file into `dir` (created, with dir/maps). Throws std::runtime_error naming the
/// file that could not be written.
void write_outputs(const std::string& dir, const SuiteResult& result, const RunMeta& meta);

}  // namespace tofpipe::bench
