// Process registration with RouDi, guarded by a fast socket probe (trap: without RouDi,
// PoshRuntime::initRuntime waits PROCESS_WAITING_FOR_ROUDI_TIMEOUT = 60 s, then aborts).
#include "tofpipe/transport/runtime.hpp"

#include <time.h>
#include <unistd.h>

#include <mutex>

#include "iceoryx_hoofs/log/logmanager.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"
#include "live_mempools.hpp"
#include "tofpipe/transport/roudi.hpp"
#include "tofpipe/transport/roudi_config.hpp"

namespace tofpipe::transport {
namespace {

struct RuntimeState {
  std::mutex mutex;
  bool attempted = false;
  Status status;
  std::string name;
  RoudiConfig config;
};

RuntimeState& state() {
  static RuntimeState instance;
  return instance;
}

bool valid_runtime_name(const std::string& name) {
  if (name.empty() || name.size() > iox::MAX_RUNTIME_NAME_LENGTH) return false;
  for (char c : name) {
    if (c == '/' || c == '\0') return false;
  }
  return true;
}

}  // namespace

Status init(const InitOptions& options) {
  RuntimeState& s = state();
  std::lock_guard lock(s.mutex);
  if (s.attempted) return s.status;

  const std::string name =
      options.app_name.empty() ? "tofpipe_" + std::to_string(::getpid()) : options.app_name;
  if (!valid_runtime_name(name)) {
    return make_status(TransportError::invalid_options,
                       "runtime name '" + name + "' must be 1.." +
                           std::to_string(iox::MAX_RUNTIME_NAME_LENGTH) + " chars without '/'");
  }
  const std::string config_path =
      options.roudi_config_path.empty() ? default_roudi_config_path() : options.roudi_config_path;
  auto config = load_roudi_config(config_path);
  if (!config) return Status{config.error()};

  if (!wait_for_roudi(options.roudi_wait)) {
    // Not cached: a later init() may succeed once RouDi is up.
    return make_status(TransportError::roudi_not_running,
                       "iox-roudi is not running (no answer on " + std::string{kRoudiSocketPath} +
                           " within " + std::to_string(options.roudi_wait.count()) +
                           " ms); start it with `iox-roudi -c config/roudi.toml` or use "
                           "`tofpipe launch`");
  }
  s.attempted = true;
  s.config = std::move(config).value();
  s.name = name;
  // RouDi answers; registration takes a few ms. It can still block if RouDi dies in between —
  // a window of microseconds, accepted.
  // iceoryx logs every segment mapping at debug level by default; keep warnings and errors.
  iox::log::LogManager::GetLogManager().SetDefaultLogLevel(iox::log::LogLevel::kWarn,
                                                           iox::log::LogLevelOutput::kHideLogLevel);
  iox::runtime::PoshRuntime::initRuntime(iox::RuntimeName_t(iox::cxx::TruncateToCapacity, name));
  detail::start_live_mempool_probe();
  s.status = Status::success();
  return s.status;
}

bool initialized() noexcept {
  RuntimeState& s = state();
  std::lock_guard lock(s.mutex);
  return s.attempted && s.status.ok();
}

std::string app_name() {
  RuntimeState& s = state();
  std::lock_guard lock(s.mutex);
  return s.name;
}

const RoudiConfig& active_roudi_config() noexcept {
  return state().config;
}

std::uint64_t monotonic_now_ns() noexcept {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000ull +
         static_cast<std::uint64_t>(now.tv_nsec);
}

}  // namespace tofpipe::transport
