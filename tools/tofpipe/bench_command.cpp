// `tofpipe bench` (bench_command.hpp).
#include "bench_command.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "tofpipe/bench/runner.hpp"
#include "tofpipe/bench/suite.hpp"
#include "tofpipe/bench/writers.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/sim/progress_bar.hpp"

#ifndef TOFPIPE_SOURCE_DIR
#define TOFPIPE_SOURCE_DIR "."
#endif

namespace tofpipe::cli {
namespace {

struct BenchArguments {
  std::string suite = std::string(TOFPIPE_SOURCE_DIR) + "/bench/suites/full.yaml";
  std::string out;
  std::uint32_t threads = 0;
  bool no_charts = false;
  std::string report;
  bool quiet = false;
  bool verbose = false;
};

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs a python helper; false (with a warning naming the cause) if it cannot or fails.
bool run_python(const std::string& script, const std::string& args, const char* what) {
  const std::string path = std::string(TOFPIPE_SOURCE_DIR) + "/" + script;
  if (std::system("command -v python3 >/dev/null 2>&1") != 0) {
    std::cerr << "tofpipe bench: warning: python3 not found: no " << what
              << " (the measurements in the output folder stand)\n";
    return false;
  }
  if (!std::filesystem::exists(path)) {
    std::cerr << "tofpipe bench: warning: " << path << " missing: no " << what << "\n";
    return false;
  }
  // No numpy/matplotlib pre-check here: the scripts find an interpreter that has them
  // (tools/bench/interpreter.py, e.g. /usr/bin/python3 behind a pyenv python3) and exit 3 when
  // none has.
  const int rc = std::system(("python3 " + shell_quote(path) + " " + args).c_str());
  if (WIFEXITED(rc) && WEXITSTATUS(rc) == 3) {
    std::cerr << "tofpipe bench: warning: python3 numpy/matplotlib missing (Debian: "
                 "python3-numpy python3-matplotlib, scripts/install-deps): no "
              << what << " (the measurements in the output folder stand)\n";
    return false;
  }
  if (rc != 0) {
    std::cerr << "tofpipe bench: warning: " << script << " failed (status " << rc << "): no "
              << what << "\n";
    return false;
  }
  return true;
}

int run_bench(const BenchArguments& a) {
  bench::Suite suite;
  try {
    suite = bench::load_suite(a.suite, TOFPIPE_SOURCE_DIR);
  } catch (const bench::SuiteError& e) {
    std::cerr << "tofpipe bench: error: " << e.what() << "\n";
    return runtime::kExitUsageError;
  }
  bench::RunOptions options;
  options.threads = a.threads;
  options.source_dir = TOFPIPE_SOURCE_DIR;
  auto bar = std::make_shared<sim::ProgressBar>("bench " + suite.name);
  if (!a.quiet && !a.verbose) {
    options.progress = [bar](std::uint64_t done, std::uint64_t total) { (*bar)(done, total); };
  }
  if (a.verbose) options.log = [](const std::string& line) { std::cerr << "  " << line << "\n"; };
  // Meta (git commit, date) as of the start: the tree may move while a long suite runs.
  const bench::RunMeta meta = bench::collect_meta(suite, TOFPIPE_SOURCE_DIR);
  bench::SuiteResult result;
  try {
    result = bench::run_suite(suite, options);
  } catch (const std::invalid_argument& e) {
    std::cerr << "\ntofpipe bench: error: " << e.what() << "\n";
    return runtime::kExitUsageError;
  } catch (const std::exception& e) {
    std::cerr << "\ntofpipe bench: error: " << e.what() << "\n";
    return runtime::kExitRuntimeFailure;
  }
  try {
    bench::write_outputs(a.out, result, meta);
  } catch (const std::exception& e) {
    std::cerr << "tofpipe bench: error: " << e.what() << "\n";
    return runtime::kExitRuntimeFailure;
  }
  std::cout << "tofpipe bench: " << result.rows.size() << " configurations, "
            << result.stability.size() << " stability cells x methods in " << result.wall_s
            << " s wall, " << result.cpu_s << " s CPU; wrote " << a.out << "\n";
  if (!a.no_charts) run_python("tools/bench/charts.py", shell_quote(a.out), "charts");
  if (!a.report.empty())
    run_python("tools/bench/report.py", shell_quote(a.out) + " --out " + shell_quote(a.report),
               "report");
  return runtime::kExitOk;
}

}  // namespace

void add_bench_command(CLI::App& root) {
  auto a = std::make_shared<BenchArguments>();
  CLI::App* cmd = root.add_subcommand(
      "bench",
      "Accuracy vs speed of the range methods over a suite of scenes, m, frequencies and SNR, "
      "plus two-return stability maps (docs/bench.md)");
  cmd->add_option("--suite", a->suite, "suite file (bench/suites/*.yaml)")->capture_default_str();
  cmd->add_option("--out", a->out, "output folder (results.csv, errors.csv, ...)")->required();
  cmd->add_option("--threads", a->threads, "threads of the all-cores speed (0: all cores)")
      ->capture_default_str();
  cmd->add_flag("--no-charts", a->no_charts, "do not run tools/bench/charts.py");
  cmd->add_option("--report", a->report, "also write this report (tools/bench/report.py)");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->add_flag("--verbose", a->verbose, "one line per configuration instead of the progress bar");
  cmd->callback([a] { exit_with(run_bench(*a)); });
}

}  // namespace tofpipe::cli
