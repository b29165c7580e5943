// Topic names and remapping (ROS style). A node declares topics by a short name ("moments"); the
// launch file's `remap: {moments: /cam0/moments}` rebinds it. A name without a leading '/' that is
// not remapped resolves to "/<name>". Remapping matches the name as the node declared it.
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "tofpipe/runtime/config_error.hpp"

namespace tofpipe::runtime {

/// Well-known topic every node publishes its NodeStatus on.
inline constexpr std::string_view kNodeStatusTopic = "/tofpipe/node_status";

/// Throws ConfigError (naming `origin` and the name) unless `name` is a valid topic:
/// non-empty, at most 100 characters, of [A-Za-z0-9_/], no "//", not ending in '/'.
void validate_topic_name(std::string_view name, const Origin& origin, std::string_view what);

class TopicRemap {
 public:
  TopicRemap() = default;
  /// Validates every target name; throws ConfigError naming the origin of a bad one.
  explicit TopicRemap(std::map<std::string, std::string, std::less<>> rules, Origin origin = {});

  /// "moments" → "/cam0/moments" when remapped, else "/moments"; absolute names stay as they are
  /// unless remapped themselves.
  std::string resolve(std::string_view declared_name) const;

  const std::map<std::string, std::string, std::less<>>& rules() const noexcept { return rules_; }

 private:
  std::map<std::string, std::string, std::less<>> rules_;
};

}  // namespace tofpipe::runtime
