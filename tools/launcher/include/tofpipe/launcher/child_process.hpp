// Starting node processes: fork + exec with stdout/stderr on pipes, in their own process group
// (so the launcher, not the terminal, decides when and how they stop), and with
// PR_SET_PDEATHSIG = SIGTERM, so a launcher that is itself killed leaves no orphans.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace tofpipe::launcher {

struct ChildProcess {
  pid_t pid = -1;
  int stdout_fd = -1;  ///< read end, non-blocking
  int stderr_fd = -1;  ///< read end, non-blocking
};

/// Starts argv[0] (a path) with the extra environment, `nice` (0..19) added to its priority and,
/// with `idle_scheduling`, under SCHED_IDLE (inherited by its threads; if the kernel refuses,
/// the child keeps the normal policy).
/// Throws std::runtime_error with errno text if pipe/fork fails; an exec failure shows as the
/// child exiting with code 127.
ChildProcess spawn_child(const std::vector<std::string>& argv,
                         const std::map<std::string, std::string, std::less<>>& extra_env,
                         int nice = 0, bool idle_scheduling = false);

/// "exited with code 1", "killed by signal 6 (Aborted)".
std::string describe_wait_status(int status);

struct CapturedRun {
  int exit_code = -1;  ///< -1 if it did not exit normally (signal or timeout)
  std::string output;  ///< stdout and stderr together
  bool timed_out = false;
};

/// Runs argv to completion (SIGKILL after `timeout`) and captures its output.
CapturedRun run_and_capture(const std::vector<std::string>& argv,
                            const std::map<std::string, std::string, std::less<>>& extra_env,
                            std::chrono::milliseconds timeout);

}  // namespace tofpipe::launcher
