// Locates an address among this process's /dev/shm mappings (/proc/self/maps).
#include "tofpipe/transport/shared_memory.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace tofpipe::transport {

std::optional<SharedMemoryLocation> locate_in_shared_memory(const void* address) {
  const auto target = reinterpret_cast<std::uintptr_t>(address);
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    // "start-end perms offset dev inode path"
    unsigned long long start = 0, end = 0, file_offset = 0;
    char perms[8] = {};
    char device[32] = {};
    unsigned long long inode = 0;
    int path_at = 0;
    if (std::sscanf(line.c_str(), "%llx-%llx %7s %llx %31s %llu %n", &start, &end, perms,
                    &file_offset, device, &inode, &path_at) < 6 ||
        path_at <= 0) {
      continue;
    }
    const std::string path = line.substr(static_cast<std::size_t>(path_at));
    if (path.rfind("/dev/shm/", 0) != 0) continue;
    if (target >= start && target < end) {
      return SharedMemoryLocation{path, file_offset + (target - start)};
    }
  }
  return std::nullopt;
}

}  // namespace tofpipe::transport
