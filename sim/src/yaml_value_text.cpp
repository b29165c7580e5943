// Values from YAML input in error messages (yaml_value_text.hpp).
#include "tofpipe/sim/yaml_value_text.hpp"

#include <yaml-cpp/yaml.h>

namespace tofpipe::sim {

std::string quote_value(std::string_view text) {
  constexpr std::size_t kMaxShown = 80;  // bytes of the value kept in a message
  std::string out = "\"";
  for (char c : text.substr(0, kMaxShown)) {
    const bool control = static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    out += control ? '?' : c;
  }
  if (text.size() > kMaxShown) out += "...";
  return out + "\"";
}

std::string describe_yaml_value(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return quote_value(node.Scalar());
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Null:
      return "empty";
    default:
      return "undefined";
  }
}

}  // namespace tofpipe::sim
