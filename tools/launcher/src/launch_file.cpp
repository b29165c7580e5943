#include "tofpipe/launcher/launch_file.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "tofpipe/launcher/substitution.hpp"
#include "tofpipe/runtime/topic_names.hpp"

namespace tofpipe::launcher {
namespace fs = std::filesystem;
using runtime::ConfigError;
using runtime::Origin;

std::string_view to_string(RestartPolicy policy) noexcept {
  switch (policy) {
    case RestartPolicy::never:
      return "never";
    case RestartPolicy::on_failure:
      return "on-failure";
    case RestartPolicy::always:
      return "always";
  }
  return "unknown";
}

namespace {

constexpr int kMaxIncludeDepth = 16;

// One launch file being read: its path, its resolved arguments, where to put errors.
struct FileScope {
  std::string path;  // as given (relative paths stay readable in messages)
  std::string dir;   // absolute directory, for includes and $(dirname)
  std::map<std::string, std::string, std::less<>> args;
};

Origin origin_of(const FileScope& scope, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return Origin{scope.path, mark.line >= 0 ? mark.line + 1 : 0};
}

std::string where(const FileScope& scope, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return scope.path;
  return fmt::format("{}:{}:{}", scope.path, mark.line + 1, mark.column + 1);
}

[[noreturn]] void fail(const FileScope& scope, const YAML::Node& node, const std::string& what) {
  throw ConfigError(fmt::format("{}: {}", where(scope, node), what));
}

void require_map(const FileScope& scope, const YAML::Node& node, std::string_view field) {
  if (!node.IsMap()) fail(scope, node, fmt::format("'{}' must be a map (key: value)", field));
}

void require_keys(const FileScope& scope, const YAML::Node& map, std::string_view what,
                  std::initializer_list<std::string_view> allowed) {
  for (const auto& item : map) {
    const auto key = item.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      fail(scope, item.first,
           fmt::format("unknown field '{}' in {} (allowed: {})", key, what,
                       fmt::join(allowed, ", ")));
    }
  }
}

std::string scalar(const FileScope& scope, const YAML::Node& node, std::string_view field) {
  if (!node.IsScalar()) fail(scope, node, fmt::format("'{}' must be a scalar value", field));
  SubstitutionContext context{&scope.args, scope.dir};
  return substitute(node.Scalar(), context, origin_of(scope, node));
}

std::map<std::string, std::string, std::less<>> scalar_map(const FileScope& scope,
                                                           const YAML::Node& node,
                                                           std::string_view field) {
  std::map<std::string, std::string, std::less<>> out;
  if (!node || node.IsNull()) return out;
  require_map(scope, node, field);
  for (const auto& item : node) {
    const std::string key = scalar(scope, item.first, field);
    out[key] = scalar(scope, item.second, fmt::format("{}.{}", field, key));
  }
  return out;
}

bool valid_node_name(std::string_view name) {
  if (name.empty() || name.size() > 63) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

YAML::Node load_yaml(const std::string& path, const std::string& included_from) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw ConfigError(fmt::format("{}launch file '{}' does not exist or is not a file",
                                  included_from.empty() ? "" : included_from + ": ", path));
  }
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(fmt::format("{}:{}:{}: malformed YAML: {}", path, e.mark.line + 1,
                                  e.mark.column + 1, e.msg));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: cannot read launch file: {}", path, e.what()));
  }
}

// Resolves the `args:` section: given values (command line or include) beat the includer's
// value of the same name, which beats the default.
void resolve_args(FileScope& scope, const YAML::Node& args_node, const ArgumentOverrides& given,
                  const std::map<std::string, std::string, std::less<>>* inherited,
                  bool top_level) {
  std::set<std::string, std::less<>> declared;
  if (args_node && !args_node.IsNull()) {
    require_map(scope, args_node, "args");
    for (const auto& item : args_node) {
      const auto name = item.first.as<std::string>();
      declared.insert(name);
      std::optional<std::string> value;
      if (const auto it = given.find(name); it != given.end()) {
        value = it->second;
      } else if (inherited != nullptr && inherited->count(name) > 0) {
        value = inherited->find(name)->second;
      } else if (item.second.IsScalar()) {
        value = scalar(scope, item.second, fmt::format("args.{}", name));
      } else if (item.second.IsMap()) {
        require_keys(scope, item.second, fmt::format("argument '{}'", name),
                     {"default", "description"});
        if (item.second["default"]) {
          value = scalar(scope, item.second["default"], fmt::format("args.{}.default", name));
        }
      } else if (!item.second.IsNull()) {
        fail(
            scope, item.second,
            fmt::format("argument '{}' must be a default value or {{default, description}}", name));
      }
      if (!value) {
        fail(scope, item.first,
             fmt::format("launch argument '{}' has no default and was not given (pass {}:=<value>)",
                         name, name));
      }
      // Arguments declared earlier in the same file may be used in later defaults.
      scope.args[name] = *value;
    }
  }
  for (const auto& [name, value] : given) {
    if (declared.count(name) == 0) {
      std::vector<std::string> names(declared.begin(), declared.end());
      throw ConfigError(fmt::format(
          "{}: launch argument '{}' (given {}) is not declared in its 'args:' (declared: {})",
          scope.path, name, top_level ? "on the command line" : "by the include",
          names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
    }
  }
}

int parse_int_field(const FileScope& scope, const YAML::Node& node, std::string_view field,
                    int min_value, int max_value) {
  const std::string text = scalar(scope, node, field);
  int value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || ptr != text.data() + text.size() || value < min_value ||
      value > max_value) {
    fail(scope, node,
         fmt::format("'{}' = '{}' must be an integer in [{}, {}]", field, text, min_value,
                     max_value));
  }
  return value;
}

NodeSpec parse_node(const FileScope& scope, const YAML::Node& entry) {
  if (!entry.IsMap()) fail(scope, entry, "each entry of 'nodes' must be a map with name and type");
  require_keys(
      scope, entry, "a node",
      {"name", "type", "params", "remap", "restart", "max_restarts", "nice", "scheduling", "env"});
  NodeSpec spec;
  spec.origin = origin_of(scope, entry);
  if (!entry["type"]) fail(scope, entry, "node has no 'type' (the X of tofpipe_node_X)");
  spec.type = scalar(scope, entry["type"], "type");
  if (!valid_node_name(spec.type)) {
    fail(scope, entry["type"],
         fmt::format("node type '{}' must be 1..63 characters of [A-Za-z0-9_]", spec.type));
  }
  spec.name = entry["name"] ? scalar(scope, entry["name"], "name") : spec.type;
  if (!valid_node_name(spec.name)) {
    fail(scope, entry["name"] ? entry["name"] : entry,
         fmt::format("node name '{}' must be 1..63 characters of [A-Za-z0-9_]", spec.name));
  }
  const std::string node_label = fmt::format("node '{}'", spec.name);
  if (const YAML::Node params = entry["params"]; params && !params.IsNull()) {
    require_map(scope, params, "params");
    for (const auto& item : params) {
      const auto key = item.first.as<std::string>();
      std::string text;
      if (item.second.IsSequence()) {
        // A list of scalars travels as its flow text "[a, b, c]" (ParameterSet::declare_list).
        std::vector<std::string> elements;
        for (auto it = item.second.begin(); it != item.second.end(); ++it) {
          const YAML::Node element = *it;
          if (!element.IsScalar()) {
            fail(scope, element,
                 fmt::format("{}: parameter '{}': list elements must be scalars", node_label, key));
          }
          std::string value = scalar(scope, element, fmt::format("params.{}", key));
          if (value.find_first_of(",[]") != std::string::npos) {
            fail(
                scope, element,
                fmt::format("{}: parameter '{}': list element '{}' may not contain ',', '[' or ']'",
                            node_label, key, value));
          }
          elements.push_back(std::move(value));
        }
        text = fmt::format("[{}]", fmt::join(elements, ", "));
      } else if (item.second.IsScalar()) {
        text = scalar(scope, item.second, fmt::format("params.{}", key));
      } else {
        fail(scope, item.second,
             fmt::format("{}: parameter '{}' must be a scalar or a list of scalars", node_label,
                         key));
      }
      spec.params[key] = runtime::RawParameter{text, origin_of(scope, item.second)};
    }
  }
  spec.remap = scalar_map(scope, entry["remap"], "remap");
  for (const auto& [from, to] : spec.remap) {
    runtime::validate_topic_name(from, spec.origin, fmt::format("{}: remap source", node_label));
    runtime::validate_topic_name(to, spec.origin, fmt::format("{}: remap target", node_label));
  }
  spec.env = scalar_map(scope, entry["env"], "env");
  if (const YAML::Node restart = entry["restart"]) {
    const std::string text = scalar(scope, restart, "restart");
    if (text == "never") {
      spec.restart = RestartPolicy::never;
    } else if (text == "on-failure") {
      spec.restart = RestartPolicy::on_failure;
    } else if (text == "always") {
      spec.restart = RestartPolicy::always;
    } else {
      fail(scope, restart,
           fmt::format("{}: restart '{}' must be never, on-failure or always", node_label, text));
    }
  }
  if (const YAML::Node max = entry["max_restarts"]) {
    spec.max_restarts = parse_int_field(scope, max, "max_restarts", 0, 1000);
  }
  if (const YAML::Node nice = entry["nice"])
    spec.nice = parse_int_field(scope, nice, "nice", 0, 19);
  if (const YAML::Node scheduling = entry["scheduling"]) {
    const std::string text = scalar(scope, scheduling, "scheduling");
    if (text == "idle") {
      spec.idle_scheduling = true;
    } else if (text != "normal") {
      fail(scope, scheduling, fmt::format("'scheduling' = '{}' must be normal or idle", text));
    }
  }
  return spec;
}

void load_scope(LaunchDescription& out, FileScope& scope, const YAML::Node& root,
                const ArgumentOverrides& given,
                const std::map<std::string, std::string, std::less<>>* inherited,
                std::vector<std::string>& stack);

void load_into(LaunchDescription& out, const std::string& path, const ArgumentOverrides& given,
               const std::map<std::string, std::string, std::less<>>* inherited,
               std::vector<std::string>& stack, const std::string& included_from) {
  const std::string canonical = fs::weakly_canonical(fs::absolute(path)).string();
  if (std::find(stack.begin(), stack.end(), canonical) != stack.end()) {
    throw ConfigError(fmt::format("{}: include cycle: '{}' includes itself (via {})", included_from,
                                  path, fmt::join(stack, " -> ")));
  }
  if (stack.size() >= kMaxIncludeDepth) {
    throw ConfigError(
        fmt::format("{}: includes nested deeper than {}", included_from, kMaxIncludeDepth));
  }
  const YAML::Node root = load_yaml(path, included_from);
  FileScope scope{path, fs::path(canonical).parent_path().string(), {}};
  try {
    load_scope(out, scope, root, given, inherited, stack);
  } catch (const YAML::Exception& e) {
    // A conversion yaml-cpp refused (e.g. a key that is not a scalar): still name file and line.
    throw ConfigError(fmt::format("{}:{}:{}: {}", path, e.mark.line + 1, e.mark.column + 1, e.msg));
  }
}

void load_scope(LaunchDescription& out, FileScope& scope, const YAML::Node& root,
                const ArgumentOverrides& given,
                const std::map<std::string, std::string, std::less<>>* inherited,
                std::vector<std::string>& stack) {
  const std::string& path = scope.path;
  const std::string canonical = fs::weakly_canonical(fs::absolute(path)).string();
  if (root.IsNull()) {
    throw ConfigError(
        fmt::format("{}: launch file is empty (expected 'nodes:' and/or 'include:')", path));
  }
  if (!root.IsMap()) fail(scope, root, "a launch file must be a map with args, include, nodes");
  require_keys(scope, root, "a launch file", {"args", "include", "nodes"});
  resolve_args(scope, root["args"], given, inherited, stack.empty());
  if (stack.empty()) out.args = scope.args;

  stack.push_back(canonical);
  if (const YAML::Node includes = root["include"]; includes && !includes.IsNull()) {
    if (!includes.IsSequence()) fail(scope, includes, "'include' must be a list of {file, args}");
    for (auto it = includes.begin(); it != includes.end(); ++it) {
      const YAML::Node entry = *it;
      YAML::Node file_node;
      ArgumentOverrides include_args;
      if (entry.IsScalar()) {
        file_node = entry;
      } else if (entry.IsMap()) {
        require_keys(scope, entry, "an include", {"file", "args"});
        if (!entry["file"]) fail(scope, entry, "include has no 'file'");
        file_node = entry["file"];
        include_args = scalar_map(scope, entry["args"], "include.args");
      } else {
        fail(scope, entry, "an include entry must be a file name or {file, args}");
      }
      fs::path file = scalar(scope, file_node, "include.file");
      if (file.is_relative()) file = fs::path(scope.dir) / file;
      load_into(out, file.lexically_normal().string(), include_args, &scope.args, stack,
                where(scope, file_node));
    }
  }
  if (const YAML::Node nodes = root["nodes"]; nodes && !nodes.IsNull()) {
    if (!nodes.IsSequence()) fail(scope, nodes, "'nodes' must be a list of nodes");
    for (const auto& entry : nodes) {
      NodeSpec spec = parse_node(scope, entry);
      for (const auto& other : out.nodes) {
        if (other.name == spec.name) {
          throw ConfigError(fmt::format("{}: duplicate node name '{}' (first defined at {})",
                                        spec.origin.to_string(), spec.name,
                                        other.origin.to_string()));
        }
      }
      out.nodes.push_back(std::move(spec));
    }
  }
  stack.pop_back();
}

}  // namespace

LaunchDescription load_launch_file(const std::string& path, const ArgumentOverrides& overrides) {
  LaunchDescription out;
  out.file = path;
  std::vector<std::string> stack;
  load_into(out, path, overrides, nullptr, stack, {});
  if (out.nodes.empty()) {
    throw ConfigError(fmt::format("{}: the launch file (with its includes) starts no nodes", path));
  }
  return out;
}

ArgumentOverrides parse_argument_overrides(const std::vector<std::string>& words) {
  ArgumentOverrides out;
  for (const auto& word : words) {
    const auto pos = word.find(":=");
    if (pos == std::string::npos || pos == 0) {
      throw ConfigError(
          fmt::format("<command line>: '{}' is not a launch argument (write name:=value)", word));
    }
    out[word.substr(0, pos)] = word.substr(pos + 2);
  }
  return out;
}

}  // namespace tofpipe::launcher
