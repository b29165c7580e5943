// `tofpipe evaluate` (evaluate_command.hpp).
#include "evaluate_command.hpp"

#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "tofpipe/range/evaluation.hpp"
#include "tofpipe/runtime/exit_code.hpp"

namespace tofpipe::cli {
namespace {

struct EvaluateArguments {
  range::EvaluationOptions options;
  std::string method = "all";
  double frequency_mhz = 0;
  std::string json;
  bool no_shot_noise = false;
  bool quiet = false;
};

int run_evaluate(EvaluateArguments& a) {
  range::EvaluationOptions& o = a.options;
  if (a.method != "all") {
    const auto method = core::method_from_string(a.method);
    if (!method) {
      std::cerr << "tofpipe evaluate: error: --method " << a.method
                << ": not one of all, naive, two_frequency, two_dirac, mese, pisarenko, "
                   "adaptive\n";
      return runtime::kExitUsageError;
    }
    o.methods = {*method};
  }
  o.base_frequency_hz = a.frequency_mhz * 1e6;
  o.shot_noise = !a.no_shot_noise;
  if (!a.quiet) o.progress = [](std::string_view line) { std::cerr << "  " << line << "\n"; };
  range::EvaluationResult result;
  try {
    result = range::evaluate(o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "tofpipe evaluate: error: " << e.what() << "\n";
    return runtime::kExitUsageError;
  } catch (const std::exception& e) {
    std::cerr << "tofpipe evaluate: error: " << e.what() << "\n";
    return runtime::kExitRuntimeFailure;
  }
  std::cout << range::format_table(result);
  if (!a.json.empty()) {
    std::ofstream file(a.json);
    file << range::format_json(result);
    if (!file) {
      std::cerr << "tofpipe evaluate: error: cannot write " << a.json << "\n";
      return runtime::kExitRuntimeFailure;
    }
    std::cout << "wrote " << a.json << "\n";
  }
  return runtime::kExitOk;
}

}  // namespace

void add_evaluate_command(CLI::App& root) {
  auto a = std::make_shared<EvaluateArguments>();
  CLI::App* cmd = root.add_subcommand(
      "evaluate",
      "Range accuracy of every method against the sim's ground truth (sim -> calibration -> "
      "range in process; docs/range.md)");
  cmd->add_option("scene", a->options.scene_path, "scene file (sim/scenes/*.yaml)")->required();
  cmd->add_option("--method", a->method, "all or one method")->capture_default_str();
  cmd->add_option("--m", a->options.m, "harmonics m (0: the scene's)")->capture_default_str();
  cmd->add_option("--frequency-mhz", a->frequency_mhz, "base frequency [MHz] (0: the scene's)")
      ->capture_default_str();
  cmd->add_option("--frames", a->options.frames, "output frames evaluated")->capture_default_str();
  cmd->add_option("--takes", a->options.takes, "takes averaged per frame (0: the scene's)")
      ->capture_default_str();
  cmd->add_option("--width", a->options.width, "override the camera width [px] (0: scene's)");
  cmd->add_option("--height", a->options.height, "override the camera height [px] (0: scene's)");
  cmd->add_option("--calibration-takes", a->options.calibration_takes,
                  "takes of the calibration setup recorded into the table")
      ->capture_default_str();
  cmd->add_option("--threads", a->options.threads, "range threads (0: all cores)")
      ->capture_default_str();
  cmd->add_option("--noise-sigma", a->options.noise_sigma,
                  "noise sigma per complex moment for adaptive/two_frequency (0: measured)")
      ->capture_default_str();
  cmd->add_option("--sigma-px", a->options.smoothing_sigma_px,
                  "calibration Gaussian smoothing sigma [px] (0: off)")
      ->capture_default_str();
  cmd->add_option("--threshold", a->options.relative_threshold,
                  "relative threshold: a return counts if its weight >= this x the strongest")
      ->capture_default_str();
  cmd->add_option("--max-sparse-returns", a->options.adaptive_max_sparse_returns,
                  "adaptive: sparse fits of more returns go to the MESE (0: max(1, m - 2); the "
                  "range node's adaptive_max_sparse_returns)")
      ->check(CLI::Range(0, 8))
      ->capture_default_str();
  cmd->add_flag("--no-shot-noise", a->no_shot_noise, "turn the sensor's shot noise off");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  cmd->add_option("--json", a->json, "also write the results as JSON to this file");
  cmd->callback([a] { exit_with(run_evaluate(*a)); });
}

}  // namespace tofpipe::cli
