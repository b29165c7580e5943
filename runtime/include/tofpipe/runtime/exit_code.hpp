// Process exit codes, the same for every tofpipe process: the `tofpipe` CLI and each of its
// subcommands, the launcher, and every node. Scripts and tests branch on them, so they never change
// meaning (docs/runtime-and-launch.md lists them).
#pragma once

#include <string_view>

namespace tofpipe::runtime {

enum ExitCode : int {
  kExitOk = 0,              ///< finished, or stopped cleanly by SIGINT/SIGTERM
  kExitRuntimeFailure = 1,  ///< something failed while running (I/O, transport, a crash we caught)
  kExitUsageError = 2,  ///< bad command line, launch file or parameter: fix the input, do not retry
  kExitUnavailable = 3,  ///< a dependency is missing: iox-roudi not on PATH / RouDi not running
  kExitNodeFailed = 4,   ///< launcher: a node failed and was not (or no longer) restarted
};

constexpr std::string_view exit_code_meaning(int code) noexcept {
  switch (code) {
    case kExitOk:
      return "ok";
    case kExitRuntimeFailure:
      return "runtime failure";
    case kExitUsageError:
      return "usage or configuration error";
    case kExitUnavailable:
      return "dependency unavailable";
    case kExitNodeFailed:
      return "a node failed";
  }
  return "unknown exit code";
}

}  // namespace tofpipe::runtime
