// Per-process connection to RouDi. Call transport::init() once, early in main(), before creating
// publishers or subscribers. It first checks that RouDi answers (< 2 s), because iceoryx's own
// registration waits 60 s and then aborts the process when RouDi is absent.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "tofpipe/transport/error.hpp"

namespace tofpipe::transport {

struct InitOptions {
  /// iceoryx runtime name; unique per live process on this host (max 100 chars, no '/').
  /// Empty: "tofpipe_<pid>".
  std::string app_name{};
  /// How long to wait for RouDi to answer on its socket before giving up.
  std::chrono::milliseconds roudi_wait{1500};
  /// RouDi config whose mempools bound the loan size when RouDi's live MemPool introspection
  /// (probed in the background from init() on) is not available. Empty: the path from env
  /// TOFPIPE_ROUDI_CONFIG, else the repository's config/roudi.toml.
  std::string roudi_config_path{};
};

/// Registers this process with RouDi. Idempotent (a second call with any name returns the first
/// call's status). Errors: roudi_not_running ("iox-roudi is not running; start it with
/// `iox-roudi -c config/roudi.toml` or use `tofpipe launch`"), config_error, runtime_init_failed.
Status init(const InitOptions& options = {});

/// True after a successful init().
bool initialized() noexcept;

/// The runtime name registered with RouDi (empty before init()).
std::string app_name();

/// CLOCK_MONOTONIC [ns]: the clock of every header stamp (same clock in all processes of a
/// host, never jumps; latency = subscriber now − header.stamp_capture_ns).
std::uint64_t monotonic_now_ns() noexcept;

}  // namespace tofpipe::transport
