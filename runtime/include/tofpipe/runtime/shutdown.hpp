// Clean shutdown on SIGINT and SIGTERM. The handler only stores to a lock-free atomic
// (async-signal-safe); the node's loop sees the flag and tears down in order (RAII, outside the
// handler). A second signal while shutting down is the same request, not a harder kill: the
// launcher escalates to SIGKILL itself after its grace period.
#pragma once

#include <chrono>

namespace tofpipe::runtime {

/// Installs the SIGINT/SIGTERM handlers (without SA_RESTART, so blocking sleeps wake up) and
/// ignores SIGPIPE (a closed launcher pipe must not kill the node). Idempotent.
void install_shutdown_handlers();

bool shutdown_requested() noexcept;
/// The signal that asked for the shutdown (SIGINT, SIGTERM), 0 if none or requested in-process.
int shutdown_signal() noexcept;
/// Request the shutdown from inside the process (e.g. a node that has finished its work).
void request_shutdown() noexcept;
/// For tests: forget a previous request.
void reset_shutdown_request() noexcept;

/// Sleeps until `deadline` (steady clock) or until a shutdown is requested, whichever is first.
/// Returns false when it woke for a shutdown. Wakes at least every 20 ms to re-check the flag.
bool sleep_until_or_shutdown(std::chrono::steady_clock::time_point deadline) noexcept;

}  // namespace tofpipe::runtime
