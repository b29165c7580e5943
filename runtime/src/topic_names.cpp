#include "tofpipe/runtime/topic_names.hpp"

#include <fmt/format.h>

namespace tofpipe::runtime {

void validate_topic_name(std::string_view name, const Origin& origin, std::string_view what) {
  auto bad = [&](std::string_view why) {
    throw ConfigError(fmt::format("{}: {} '{}' is not a valid topic name: {}", origin.to_string(),
                                  what, name, why));
  };
  if (name.empty()) bad("it is empty");
  // iceoryx service strings are at most 100 characters (capro::IdString_t).
  if (name.size() > 100) bad("longer than 100 characters");
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '/';
    if (!ok) bad("only letters, digits, '_' and '/' are allowed");
  }
  if (name.find("//") != std::string_view::npos) bad("contains '//'");
  if (name.size() > 1 && name.back() == '/') bad("ends with '/'");
}

TopicRemap::TopicRemap(std::map<std::string, std::string, std::less<>> rules, Origin origin)
    : rules_(std::move(rules)) {
  for (const auto& [from, to] : rules_) {
    validate_topic_name(from, origin, "remap source");
    validate_topic_name(to, origin, fmt::format("remap target of '{}'", from));
  }
}

namespace {
// "/" + name, written with append: g++ 12 warns (-Wrestrict, a false positive) on operator+.
std::string absolute(std::string_view name) {
  std::string out;
  if (name.empty() || name.front() != '/') out.push_back('/');
  out.append(name);
  return out;
}
}  // namespace

std::string TopicRemap::resolve(std::string_view declared_name) const {
  if (const auto it = rules_.find(declared_name); it != rules_.end()) return absolute(it->second);
  return absolute(declared_name);
}

}  // namespace tofpipe::runtime
