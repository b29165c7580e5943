// Which topics exist right now (for `tofpipe topic list`), from iceoryx 2.0's ServiceDiscovery.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "tofpipe/transport/chunk_info.hpp"
#include "tofpipe/transport/error.hpp"

namespace tofpipe::transport {

struct TopicInfo {
  std::string topic{};  ///< e.g. "/camera0/moments"
};

/// Topics offered by tofpipe publishers on this host, sorted by name. Requires init().
Result<std::vector<TopicInfo>> list_topics();

/// The ChunkInfo of the newest sample of `topic` (its type name, version, hash, sequence):
/// subscribes briefly with history_request 1 and waits up to `timeout`. timeout if the topic has
/// no publisher history. Setup path (allocates). Requires init().
Result<ChunkInfo> peek_topic(const std::string& topic, std::chrono::milliseconds timeout);

}  // namespace tofpipe::transport
