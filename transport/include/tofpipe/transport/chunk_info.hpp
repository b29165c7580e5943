// The iceoryx user header the transport writes in front of every payload: who the payload is
// (type name, version, layout hash) and the publisher's own per-topic sequence and stamp. POD,
// so it means the same thing in every process.
#pragma once

#include <cstdint>
#include <string_view>

namespace tofpipe::transport {

inline constexpr std::uint32_t kChunkInfoVersion = 1;
inline constexpr std::size_t kMaxTypeNameLength = 63;

struct ChunkInfo {
  char type_name[kMaxTypeNameLength + 1];  ///< NUL-terminated message type name
  std::uint32_t type_version;              ///< the message's `version`
  std::uint32_t chunk_info_version;        ///< kChunkInfoVersion
  std::uint64_t layout_hash;               ///< the message's layout hash
  std::uint64_t payload_size;              ///< sizeof the message [bytes]
  std::uint64_t publisher_id;              ///< unique per publisher on the host (pid << 20 | n)
  std::uint64_t publish_sequence;          ///< 0,1,2,... per publisher: gaps are drops
  std::uint64_t stamp_publish_ns;          ///< CLOCK_MONOTONIC at publish() [ns]

  std::string_view name() const noexcept { return std::string_view{type_name}; }
};

}  // namespace tofpipe::transport
