#include "tofpipe/runtime/node_options.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

namespace tofpipe::runtime {
namespace {

// "key:=value" → {key, value}; throws naming the argument.
std::pair<std::string, std::string> split_assignment(std::string_view text, std::string_view flag) {
  const auto pos = text.find(":=");
  if (pos == std::string_view::npos || pos == 0) {
    throw ConfigError(
        fmt::format("<command line>: {} '{}' must look like name:=value", flag, text));
  }
  return {std::string(text.substr(0, pos)), std::string(text.substr(pos + 2))};
}

void decode_config(std::string_view text, NodeOptions& options) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("--tofpipe-config is not valid YAML: {}", e.what()));
  }
  if (!root.IsMap()) throw ConfigError("--tofpipe-config must be a YAML map");
  try {
    if (root["name"]) options.name = root["name"].as<std::string>();
    if (root["type"]) options.type = root["type"].as<std::string>();
    if (root["file"]) options.origin.file = root["file"].as<std::string>();
    if (root["line"]) options.origin.line = root["line"].as<int>();
    if (root["log_level"]) options.log_level = root["log_level"].as<std::string>();
    if (root["status_period"]) options.status_period_s = root["status_period"].as<double>();
    const YAML::Node lines = root["param_lines"];
    for (const auto& item : root["params"]) {
      const auto key = item.first.as<std::string>();
      Origin origin = options.origin;
      if (lines && lines[key]) origin.line = lines[key].as<int>();
      options.params[key] = RawParameter{item.second.as<std::string>(), origin};
    }
    for (const auto& item : root["remap"]) {
      options.remap[item.first.as<std::string>()] = item.second.as<std::string>();
    }
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("--tofpipe-config has a malformed field: {}", e.what()));
  }
}

}  // namespace

NodeOptions parse_node_arguments(std::string_view node_type, int argc, const char* const* argv) {
  NodeOptions options;
  options.type = std::string(node_type);
  options.name = std::string(node_type);
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= argc) {
        throw ConfigError(fmt::format("<command line>: {} needs a value", arg));
      }
      return argv[++i];
    };
    if (arg == "--tofpipe-config") {
      decode_config(value(), options);
    } else if (arg == "--name") {
      options.name = std::string(value());
    } else if (arg == "-p" || arg == "--param") {
      auto [key, text] = split_assignment(value(), arg);
      options.params[key] = RawParameter{text, Origin{}};
    } else if (arg == "-r" || arg == "--remap") {
      auto [from, to] = split_assignment(value(), arg);
      options.remap[from] = to;
    } else if (arg == "--log-level") {
      options.log_level = std::string(value());
    } else if (arg == "--status-period") {
      const std::string_view text = value();
      double period = 0.0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), period);
      if (ec != std::errc{} || ptr != text.data() + text.size() || !std::isfinite(period) ||
          period < 0.05 || period > 60.0) {
        throw ConfigError(fmt::format(
            "<command line>: --status-period '{}' must be a number in [0.05, 60] s", text));
      }
      options.status_period_s = period;
    } else if (arg == "--check-params") {
      options.check_only = true;
    } else if (arg == "--list-params") {
      options.list_params = true;
    } else {
      throw ConfigError(fmt::format(
          "<command line>: unknown argument '{}' (node arguments: --name N, -p name:=value, "
          "-r from:=to, --log-level L, --status-period s, --check-params, --list-params)",
          arg));
    }
  }
  if (options.name.empty()) throw ConfigError("<command line>: the node name is empty");
  if (options.status_period_s < 0.05 || options.status_period_s > 60.0 ||
      !std::isfinite(options.status_period_s)) {
    throw ConfigError(fmt::format("{}: status_period {} must be in [0.05, 60] s",
                                  options.origin.to_string(), options.status_period_s));
  }
  return options;
}

std::string encode_node_config(const NodeOptions& options) {
  YAML::Emitter out;
  out << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << options.name;
  out << YAML::Key << "type" << YAML::Value << options.type;
  out << YAML::Key << "file" << YAML::Value << options.origin.file;
  out << YAML::Key << "line" << YAML::Value << options.origin.line;
  if (!options.log_level.empty())
    out << YAML::Key << "log_level" << YAML::Value << options.log_level;
  out << YAML::Key << "status_period" << YAML::Value << options.status_period_s;
  out << YAML::Key << "params" << YAML::Value << YAML::BeginMap;
  for (const auto& [key, raw] : options.params) {
    // DoubleQuoted keeps "007" and "true" as the exact text the launch file had.
    out << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << raw.text;
  }
  out << YAML::EndMap;
  out << YAML::Key << "param_lines" << YAML::Value << YAML::BeginMap;
  for (const auto& [key, raw] : options.params) {
    out << YAML::Key << key << YAML::Value << raw.origin.line;
  }
  out << YAML::EndMap;
  out << YAML::Key << "remap" << YAML::Value << YAML::BeginMap;
  for (const auto& [from, to] : options.remap) out << YAML::Key << from << YAML::Value << to;
  out << YAML::EndMap;
  out << YAML::EndMap;
  return out.c_str();
}

}  // namespace tofpipe::runtime
