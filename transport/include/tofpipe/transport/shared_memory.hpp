// Where a pointer lies: in which shared-memory mapping of this process and at what offset. Two
// processes that see the same (segment, offset) for a sample share one chunk: proof of zero copy.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace tofpipe::transport {

struct SharedMemoryLocation {
  std::string segment{};     ///< the mapped file, e.g. "/dev/shm/root"
  std::uint64_t offset = 0;  ///< byte offset of the pointer from the start of that file
};

/// Reads /proc/self/maps (setup path; allocates). nullopt if `address` is not in a /dev/shm
/// mapping.
std::optional<SharedMemoryLocation> locate_in_shared_memory(const void* address);

}  // namespace tofpipe::transport
