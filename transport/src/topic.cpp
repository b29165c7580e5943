// Topic name rules and the topic -> iceoryx ServiceDescription mapping (see topic.hpp).
#include "tofpipe/transport/topic.hpp"

namespace tofpipe::transport {

Status validate_topic_name(std::string_view topic) {
  auto bad = [&](const std::string& why) {
    return make_status(TransportError::invalid_topic_name,
                       "topic '" + std::string{topic} + "' " + why);
  };
  if (topic.size() < 2) return bad("is too short (e.g. \"/camera0/moments\")");
  if (topic.size() > kMaxTopicLength) {
    return bad("is " + std::to_string(topic.size()) + " chars; the limit is " +
               std::to_string(kMaxTopicLength) + " (iceoryx IdString_t)");
  }
  if (topic.front() != '/') return bad("must start with '/'");
  if (topic.back() == '/') return bad("must not end with '/'");
  for (std::size_t i = 0; i < topic.size(); ++i) {
    const char c = topic[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '/';
    if (!ok)
      return bad("contains '" + std::string(1, c) + "' at position " + std::to_string(i) +
                 " (allowed: A-Z a-z 0-9 _ /)");
    if (c == '/' && i + 1 < topic.size() && topic[i + 1] == '/') return bad("has an empty segment");
  }
  return Status::success();
}

Result<ServiceTriple> topic_to_service(std::string_view topic) {
  if (Status valid = validate_topic_name(topic); !valid) return valid.error;
  return ServiceTriple{std::string{topic}, std::string{kServiceInstance},
                       std::string{kServiceEvent}};
}

}  // namespace tofpipe::transport
