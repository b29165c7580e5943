// The mempools of a RouDi config file (the same toml the launcher passes to `iox-roudi -c`).
// iceoryx aborts the process when a loan exceeds the largest mempool, so the transport checks
// every publisher's chunk size before it loans: against RouDi's live mempools (introspection)
// when RouDi publishes them, else against this file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tofpipe/transport/error.hpp"

namespace tofpipe::transport {

struct MempoolSpec {
  std::uint64_t size = 0;   ///< chunk payload size [bytes] (the toml's `size`)
  std::uint64_t count = 0;  ///< number of chunks
};

struct RoudiConfig {
  std::string path{};
  std::vector<MempoolSpec> mempools{};  ///< all segments together, in file order

  /// Largest mempool `size` [bytes]; 0 if none.
  std::uint64_t largest_chunk_size() const noexcept;
  /// Total shared memory the pools need [bytes] (size × count, before iceoryx's chunk headers).
  std::uint64_t total_bytes() const noexcept;
  /// True if a chunk for `payload_size` bytes aligned to `payload_alignment`, with the
  /// transport's user header, fits the largest pool (iceoryx's ChunkSettings arithmetic).
  bool payload_fits(std::uint64_t payload_size, std::uint64_t payload_alignment) const noexcept;
};

/// Parses the [[segment]] / [[segment.mempool]] tables of an iceoryx 2.0 RouDi toml (the subset
/// iceoryx reads: general.version, segment, segment.mempool.size/count). Errors name file and line.
Result<RoudiConfig> load_roudi_config(const std::string& path);

/// The config init() loaded (empty mempools before init()).
const RoudiConfig& active_roudi_config() noexcept;

}  // namespace tofpipe::transport
