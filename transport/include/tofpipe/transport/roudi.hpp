// The RouDi daemon (iox-roudi): probe it, start it, stop it. Used by tests, benchmarks, the
// launcher and `tofpipe doctor`. Only one RouDi runs per host (it holds /tmp/iox-unique-roudi.lock
// and listens on the unix domain socket /tmp/roudi), so tests share it.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "tofpipe/transport/error.hpp"

namespace tofpipe::transport {

/// Path of RouDi's unix domain socket (iceoryx 2.0: IOX_UDS_SOCKET_PATH_PREFIX + "roudi").
inline constexpr const char* kRoudiSocketPath = "/tmp/roudi";

/// True if a RouDi accepts a connection on its socket right now (takes < 1 ms; never blocks).
bool roudi_running() noexcept;

/// Waits until roudi_running() or the timeout passes. Returns whether it runs.
bool wait_for_roudi(std::chrono::milliseconds timeout) noexcept;

/// The RouDi config path: env TOFPIPE_ROUDI_CONFIG if set, else <source dir>/config/roudi.toml.
std::string default_roudi_config_path();

struct RoudiOptions {
  std::string config_path{};                      ///< empty: default_roudi_config_path()
  std::string executable = "iox-roudi";           ///< looked up in PATH
  std::string log_level = "warning";              ///< iox-roudi -l
  std::chrono::milliseconds ready_timeout{5000};  ///< wait for the socket to accept
  /// iox-roudi -k: seconds RouDi waits after SIGTERM to apps before SIGKILL at its shutdown.
  int kill_delay_s = 1;
};

/// A RouDi this process may own. ensure_running() starts one only if none runs; the handle then
/// owns the child and stops it on stop() or destruction. If one was already running, the handle
/// owns nothing and stop() is a no-op.
class RoudiProcess {
 public:
  RoudiProcess() = default;
  RoudiProcess(const RoudiProcess&) = delete;
  RoudiProcess& operator=(const RoudiProcess&) = delete;
  RoudiProcess(RoudiProcess&& other) noexcept;
  RoudiProcess& operator=(RoudiProcess&& other) noexcept;
  ~RoudiProcess();

  /// Starts `iox-roudi -c <config>` unless a RouDi already runs, and waits until it accepts
  /// connections. Errors: config_error (missing file), spawn_failed, timeout (child died or
  /// never became ready; detail names the exit status).
  static Result<RoudiProcess> ensure_running(const RoudiOptions& options = {});

  /// True if this handle started the RouDi (and so will stop it).
  bool owns_child() const noexcept { return pid_ > 0; }
  pid_t pid() const noexcept { return pid_; }

  /// SIGTERM, wait up to `timeout`, then SIGKILL; waits until the socket is gone.
  Status stop(std::chrono::milliseconds timeout = std::chrono::milliseconds{3000});

 private:
  explicit RoudiProcess(pid_t pid) noexcept : pid_(pid), owner_(::getpid()) {}
  pid_t pid_ = -1;
  pid_t owner_ = -1;  // only the process that started RouDi stops it (not a forked child)
};

}  // namespace tofpipe::transport
