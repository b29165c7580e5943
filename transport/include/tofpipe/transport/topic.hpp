// Topic names and their iceoryx service descriptions.
//   topic "/camera0/moments"  ->  ServiceDescription{service = "/camera0/moments",
//                                                    instance = "tofpipe", event = "v1"}
// A topic is 2..100 characters (iceoryx IdString_t limit), starts with '/', and uses
// [A-Za-z0-9_/] with no empty segment ("//") and no trailing '/'. The message type travels in
// each chunk's user header, not in the service description, so a reader of the wrong type still
// connects and gets a clear layout_mismatch instead of silence.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "tofpipe/transport/error.hpp"

namespace tofpipe::transport {

inline constexpr std::size_t kMaxTopicLength = 100;
inline constexpr std::string_view kServiceInstance = "tofpipe";
inline constexpr std::string_view kServiceEvent = "v1";

struct ServiceTriple {
  std::string service{};
  std::string instance{};
  std::string event{};
};

/// Ok or invalid_topic_name with a detail saying which rule the name breaks.
Status validate_topic_name(std::string_view topic);

/// Maps a valid topic to its iceoryx service; invalid_topic_name otherwise.
Result<ServiceTriple> topic_to_service(std::string_view topic);

}  // namespace tofpipe::transport
