// `tofpipe launch FILE [name:=value ...]`: validate the graph, start RouDi if none runs, run and
// supervise the nodes, stop everything on Ctrl-C, stop RouDi only if this launcher started it.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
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
  double duration_s = 0;        ///< > 0: stop the graph after this long, as Ctrl-C would [s]
  double stats_interval_s = 0;  ///< > 0: print live node statistics every this many seconds
};

// `tofpipe node list --watch 0 --interval S` as a child on our terminal: the live statistics
// (rate, latency p50/p99, drops per topic) while the graph runs. It is an ordinary RouDi client;
// the launcher itself stays off the transport, because stopping RouDi kills its clients.
pid_t start_stats_watcher(double interval_s) {
  char self[4096];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) return -1;
  self[n] = '\0';
  const std::string interval = fmt::format("{}", interval_s);
  // Signals stay blocked across fork so none reaches the child's inherited handlers (see
  // launcher::spawn_child); the child restores defaults, then unblocks.
  sigset_t all, previous;
  sigfillset(&all);
  ::pthread_sigmask(SIG_SETMASK, &all, &previous);
  const pid_t pid = ::fork();
  if (pid != 0) ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::execl(self, self, "node", "list", "--watch", "0", "--interval", interval.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

void stop_stats_watcher(pid_t pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  int status = 0;
  for (int i = 0; i < 100; ++i) {  // up to 1 s, then SIGKILL
    if (::waitpid(pid, &status, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
}

void print_graph(const std::vector<launcher::ResolvedNode>& nodes,
                 const launcher::LaunchDescription& description) {
  fmt::print("launch file {}\n", description.file);
  for (const auto& [name, value] : description.args) fmt::print("  arg {} = {}\n", name, value);
  for (const auto& node : nodes) {
    fmt::print("node {} (type {}, {}, restart {}, max_restarts {})\n", node.spec.name,
               node.spec.type, node.spec.origin.to_string(), launcher::to_string(node.spec.restart),
               node.spec.max_restarts);
    fmt::print("  executable {}\n", node.executable);
    if (node.spec.nice != 0) fmt::print("  nice {}\n", node.spec.nice);
    if (node.spec.idle_scheduling) fmt::print("  scheduling idle\n");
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
  // --duration: end the run as Ctrl-C would (scripted runs such as scripts/run-sim).
  std::jthread stop_timer;
  if (options.duration_s > 0) {
    stop_timer = std::jthread([duration_s = options.duration_s](std::stop_token stop) {
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(duration_s));
      while (!stop.stop_requested() && !runtime::shutdown_requested() &&
             std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (!stop.stop_requested()) runtime::request_shutdown();
    });
  }
  const pid_t stats_pid =
      options.stats_interval_s > 0 ? start_stats_watcher(options.stats_interval_s) : -1;
  const int code = supervisor.run();
  stop_stats_watcher(stats_pid);
  if (stop_timer.joinable()) {
    stop_timer.request_stop();
    stop_timer.join();
  }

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
  cmd->add_option("--duration", options->duration_s,
                  "stop the graph after this many seconds, as Ctrl-C would (0: run until Ctrl-C)")
      ->check(CLI::Range(0.0, 86400.0));
  cmd->add_option("--stats", options->stats_interval_s,
                  "print live statistics (per node and topic: rate, latency p50/p99, drops) "
                  "every this many seconds")
      ->check(CLI::Range(0.2, 60.0));
  cmd->callback([options] { run_launch(*options); });
}

}  // namespace tofpipe::cli
