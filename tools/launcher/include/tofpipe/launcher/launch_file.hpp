// Launch files: YAML graphs in the spirit of ROS 2 launch and parameter files.
//
//   args:                             # launch arguments; `tofpipe launch f.yaml rate_hz:=60`
//     rate_hz: 30                     #   scalar = default
//     topic: {default: /demo/moments, description: "where the talker publishes"}
//     camera: {}                      #   no default: must be given (command line or include)
//   include:                          # other launch files, relative to this one
//     - file: common.yaml
//       args: {rate_hz: $(arg rate_hz)}
//   nodes:
//     - name: talker                  # unique instance name ([A-Za-z0-9_]), the log tag
//       type: test_talker             # runs executable tofpipe_node_test_talker
//       params: {rate_hz: $(arg rate_hz)}
//       remap: {moments: $(arg topic)}
//       restart: on-failure           # never | on-failure (default) | always
//       max_restarts: 5               # consecutive rapid failures before giving up
//       nice: 10                      # lower priority 0..19 (default 0), e.g. file writers
//       scheduling: idle              # normal (default) | idle: runs only on otherwise idle cores
//       env: {TOFPIPE_LOG_LEVEL: debug}
//
// Substitutions (substitution.hpp) apply to every scalar. An included file sees the values its
// `include:` entry passes and, for arguments it declares but is not passed, the includer's value
// of the same name, else its own default. Every error names the file and line (yaml-cpp Mark).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tofpipe/runtime/config_error.hpp"
#include "tofpipe/runtime/parameters.hpp"

namespace tofpipe::launcher {

enum class RestartPolicy { never, on_failure, always };

std::string_view to_string(RestartPolicy policy) noexcept;

struct NodeSpec {
  std::string name;
  std::string type;
  runtime::Origin origin;  ///< file:line of the node's entry
  std::map<std::string, runtime::RawParameter, std::less<>> params;  ///< substituted text
  std::map<std::string, std::string, std::less<>> remap;
  std::map<std::string, std::string, std::less<>> env;
  RestartPolicy restart = RestartPolicy::on_failure;
  int max_restarts = 5;
  /// Added to the node's scheduling priority (nice 0..19) before it starts: nodes off the
  /// latency path (file writers) yield the cores to the pipeline stages.
  int nice = 0;
  /// SCHED_IDLE (Linux) for the node and every thread it starts: it runs only when no
  /// normal-priority thread wants the core, so it never delays a stage's frame; `nice` is then
  /// moot. For sinks that may fall behind and drop (file writers), not for pipeline stages.
  bool idle_scheduling = false;
};

struct LaunchDescription {
  std::string file;                                      ///< the top-level launch file
  std::map<std::string, std::string, std::less<>> args;  ///< resolved top-level arguments
  std::vector<NodeSpec> nodes;  ///< in file order, includes expanded in place
};

/// "name:=value" command-line overrides of launch arguments.
using ArgumentOverrides = std::map<std::string, std::string, std::less<>>;

/// Reads and validates a launch file and everything it includes. Throws runtime::ConfigError
/// ("launch/x.yaml:7:5: ...") on malformed YAML, unknown keys, bad values, include cycles,
/// unknown or missing arguments and duplicate node names. Node types are not looked up here.
LaunchDescription load_launch_file(const std::string& path, const ArgumentOverrides& overrides);

/// Parses "name:=value" words; throws ConfigError for anything else.
ArgumentOverrides parse_argument_overrides(const std::vector<std::string>& words);

}  // namespace tofpipe::launcher
