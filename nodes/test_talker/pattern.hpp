// The payload pattern test_talker writes and test_listener checks: a value per (frame, harmonic,
// pixel) that any lost, stale or torn write changes. Integers below 2^24, so exact in float32.
#pragma once

#include <cstdint>

namespace tofpipe::nodes {

constexpr float moment_pattern(std::uint64_t sequence, std::uint32_t harmonic,
                               std::uint32_t pixel) noexcept {
  return static_cast<float>((sequence * 7u + harmonic * 131u + pixel) % 4096u);
}

}  // namespace tofpipe::nodes
