// The one clock every tofpipe process stamps with: CLOCK_MONOTONIC [ns]. It is system-wide, so a
// capture stamp taken in one process and a receive stamp taken in another subtract to a latency.
#pragma once

#include <cstdint>
#include <ctime>

namespace tofpipe::runtime {

/// Monotonic time [ns] since an arbitrary, host-wide epoch (boot).
inline std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace tofpipe::runtime
