// Internal: what RouDi's mempools really are, read from RouDi's MemPool introspection topic in a
// background thread started by init(). The toml can lie (RouDi started with another config or
// none); iceoryx aborts on a loan above the largest pool, so publishers check against this.
#pragma once

#include <chrono>
#include <cstdint>

namespace tofpipe::transport::detail {

/// Starts the probe (once; after PoshRuntime::initRuntime).
void start_live_mempool_probe();

/// Largest chunk payload size [bytes] over RouDi's user segments, waiting at most `wait` for the
/// probe; 0 if RouDi did not publish its introspection in time (then the toml is all we know).
std::uint64_t live_largest_chunk_size(std::chrono::milliseconds wait) noexcept;

}  // namespace tofpipe::transport::detail
