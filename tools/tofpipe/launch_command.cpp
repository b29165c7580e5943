// `tofpipe launch FILE [name:=value ...]`: validate the graph, start RouDi if none runs, run and
// supervise the nodes, stop everything on Ctrl-C, stop RouDi only if this launcher started it.
#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_common.hpp"
#include "tofpipe/launcher/child_process.hpp"
#include "tofpipe/launcher/launch_file.hpp"
#include "tofpipe/launcher/node_lookup.hpp"
#include "tofpipe/launcher/supervisor.hpp"
#include "tofpipe/runtime/shutdown.hpp"
#include "tofpipe/transport/roudi.hpp"

namespace tofpipe::cli {
namespace {

struct LaunchOptions {
  std::string file;
  std::vector<std::string> arguments;  // name:=value
  bool check_only = false;
  bool print = false;
  bool no_color = false;
  int grace_ms = 1500;
  std::string roudi_config;
};

void print_graph(const std::vector<launcher::ResolvedNode>& nodes,
                 const launcher::LaunchDescription& description) {
  fmt::print("launch file {}\n", description.file);
  for (const auto& [name, value] : description.args) fmt::print("  arg {} = {}\n", name, value);
  for (const auto& node : nodes) {
    fmt::print("node {} (type {}, {}, restart {}, max_restarts {})\n", node.spec.name,
               node.spec.type, node.spec.origin.to_string(), launcher::to_string(node.spec.restart),
               node.spec.max_restarts);
    fmt::print("  executable {}\n", node.executable);
    for (const auto& [key, raw] : node.spec.params) {
      fmt::print("  param {} = {}\n", key, raw.text);
    }
    for (const auto& [from, to] : node.spec.remap) fmt::print("  remap {} -> {}\n", from, to);
    for (const auto& [key, value] : node.spec.env) fmt::print("  env {}={}\n", key, value);
  }
}

void run_launch(const LaunchOptions& options) {
  // 1. The launch file, its includes and arguments.
  launcher::LaunchDescription description;
  try {
    description = launcher::load_launch_file(options.file,
                                             launcher::parse_argument_overrides(options.arguments));
  } catch (const runtime::ConfigError& e) {
    fail("launch", e.what(), runtime::kExitUsageError);
  }
  // 2. Every node type must have an executable.
  std::vector<launcher::ResolvedNode> nodes;
  std::vector<std::string> errors;
  for (const auto& spec : description.nodes) {
    const auto executable = launcher::find_node_executable(spec.type);
    if (!executable) {
      const auto known = launcher::available_node_types();
      errors.push_back(fmt::format(
          "{}: node '{}': unknown node type '{}': no executable tofpipe_node_{} in {} "
          "(known types: {})",
          spec.origin.to_string(), spec.name, spec.type, spec.type,
          fmt::join(launcher::node_search_path(), ":"),
          known.empty() ? std::string("none") : fmt::format("{}", fmt::join(known, ", "))));
      continue;
    }
    nodes.push_back({spec, *executable});
  }
  if (!errors.empty())
    fail("launch", fmt::format("{}", fmt::join(errors, "\n")), runtime::kExitUsageError);
  // 3. Every node validates its parameters (--check-params) before anything starts, so a bad
  //    parameter is an error at start naming file, line, node and value, with no RouDi needed.
  for (const auto& node : nodes) {
    const launcher::CapturedRun check = launcher::run_and_capture(
        launcher::node_command_line(node, true), node.spec.env, std::chrono::seconds(10));
    if (check.exit_code != runtime::kExitOk) {
      std::string output = check.output;
      while (!output.empty() && output.back() == '\n') output.pop_back();
      errors.push_back(fmt::format("node '{}' ({}) rejected its parameters{}:\n{}", node.spec.name,
                                   node.spec.origin.to_string(),
                                   check.timed_out ? " (timed out)" : "", output));
    }
  }
  if (!errors.empty())
    fail("launch", fmt::format("{}", fmt::join(errors, "\n")), runtime::kExitUsageError);
  if (options.print) print_graph(nodes, description);
  if (options.check_only) {
    fmt::print("{}: ok ({} nodes)\n", description.file, nodes.size());
    exit_with(runtime::kExitOk);
  }

  // 4. RouDi: use the running one, or start one that we stop again at exit.
  runtime::install_shutdown_handlers();
  transport::RoudiOptions roudi_options;
  roudi_options.config_path = options.roudi_config;
  auto roudi = transport::RoudiProcess::ensure_running(roudi_options);
  if (!roudi) {
    fail("launch", "cannot start RouDi: " + roudi.error().message(), runtime::kExitUnavailable);
  }
  if (roudi->owns_child()) {
    launcher::launcher_say(fmt::format("started iox-roudi (pid {})", roudi->pid()));
  } else {
    launcher::launcher_say("using the RouDi that is already running");
  }

  // 5. Run the graph until Ctrl-C or until it fails.
  launcher::SupervisorOptions supervisor_options;
  supervisor_options.grace_period = std::chrono::milliseconds(options.grace_ms);
  supervisor_options.color = !options.no_color && ::isatty(STDERR_FILENO) != 0;
  launcher::Supervisor supervisor(std::move(nodes), supervisor_options);
  const int code = supervisor.run();

  if (roudi->owns_child()) {
    const transport::Status stopped = roudi->stop(std::chrono::milliseconds(2000));
    launcher::launcher_say(stopped.ok() ? "stopped iox-roudi"
                                        : "stopping iox-roudi: " + stopped.message());
  }
  launcher::launcher_say(fmt::format("exit {} ({})", code, runtime::exit_code_meaning(code)));
  exit_with(code);
}

}  // namespace

void add_launch_command(CLI::App& root) {
  auto options = std::make_shared<LaunchOptions>();
  CLI::App* cmd = root.add_subcommand(
      "launch",
      "Run a node graph from a YAML launch file: starts RouDi if none runs, one process per "
      "node, restarts crashed nodes, stops all on Ctrl-C.\n"
      "Exit: 0 stopped cleanly, 2 bad launch file/parameter/unknown node, 3 RouDi unavailable, "
      "4 a node failed and was not (or no longer) restarted.");
  cmd->add_option("file", options->file, "launch file, e.g. launch/demo.yaml")->required();
  cmd->add_option("arguments", options->arguments,
                  "launch arguments as name:=value (override the file's args: defaults)");
  cmd->add_flag("--check", options->check_only,
                "validate the file, node types and parameters, then exit (no RouDi needed)");
  cmd->add_flag("--print", options->print, "print the resolved graph (after substitution)");
  cmd->add_flag("--no-color", options->no_color, "do not colour the [node] prefixes");
  cmd->add_option("--grace-ms", options->grace_ms,
                  "on Ctrl-C, milliseconds between SIGTERM and SIGKILL")
      ->check(CLI::Range(100, 10000));
  cmd->add_option("--roudi-config", options->roudi_config,
                  "RouDi config if one must be started (default: $TOFPIPE_ROUDI_CONFIG or "
                  "config/roudi.toml)");
  cmd->callback([options] { run_launch(*options); });
}

}  // namespace tofpipe::cli
