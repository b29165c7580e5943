// Runs a launch graph: one process per node, their log lines prefixed with the node's name,
// crashed nodes restarted with exponential backoff, and everything stopped on SIGINT/SIGTERM
// (SIGTERM to every node's process group, SIGKILL after the grace period).
//
// Restart rules (per node, launch field `restart`):
//   never       never restarted; a failure (non-zero exit or a signal) stops the graph
//   on-failure  restarted after a failure (default); a clean exit 0 ends that node
//   always      restarted after any exit
// A node that exits with kExitUsageError (2: a bad parameter) is never restarted: retrying
// cannot fix its input. A run shorter than `rapid_failure` counts as a rapid failure; the delay
// before restart k of a streak is min(backoff_initial·2^(k-1), backoff_max); after
// `max_restarts` rapid failures in a row the launcher gives up and stops the graph.
//
// Exit code of run(): kExitOk when stopped by a signal or when every node ended cleanly;
// kExitUsageError when a node rejected its configuration; kExitNodeFailed when a node failed
// and was not (or no longer) restarted.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "tofpipe/launcher/launch_file.hpp"

namespace tofpipe::launcher {

struct SupervisorOptions {
  std::chrono::milliseconds grace_period{1500};  ///< SIGTERM → SIGKILL
  std::chrono::milliseconds backoff_initial{250};
  std::chrono::milliseconds backoff_max{5000};
  std::chrono::milliseconds rapid_failure{5000};  ///< runs shorter than this are "rapid"
  bool color = false;                             ///< colour the "[name]" prefixes
};

struct ResolvedNode {
  NodeSpec spec;
  std::string executable;  ///< absolute path of tofpipe_node_<type>
};

/// The argv the launcher runs a node with (also used for the --check-params pass).
std::vector<std::string> node_command_line(const ResolvedNode& node, bool check_only);

/// What happened to each node, for the final summary and for tests.
struct NodeOutcome {
  std::string name;
  std::uint32_t starts = 0;
  std::string last_exit;  ///< describe_wait_status() of the last exit, "" if still running
  bool gave_up = false;
};

class Supervisor {
 public:
  Supervisor(std::vector<ResolvedNode> nodes, SupervisorOptions options);
  /// Blocks until the graph is stopped (signal) or has ended/failed. Uses the runtime's
  /// shutdown flag (install_shutdown_handlers() first). Returns the exit code (see above).
  int run();
  const std::vector<NodeOutcome>& outcomes() const noexcept { return outcomes_; }

 private:
  std::vector<ResolvedNode> nodes_;
  SupervisorOptions options_;
  std::vector<NodeOutcome> outcomes_;
};

/// Writes one launcher line "[launch] text" to stderr (a single write, so lines never interleave).
void launcher_say(const std::string& text);

}  // namespace tofpipe::launcher
