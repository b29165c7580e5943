// How a node process learns its name, parameters and remappings.
//
// From the launcher: one argument `--tofpipe-config '<YAML>'`, written by encode_node_config()
// (name, type, launch file and line, params with their lines, remap, log level). By hand, ROS
// style: `--name talker -p rate_hz:=30 -r moments:=/cam0/moments --log-level debug`.
// Either way: `--check-params` validates the parameters and exits (0, or 2 with the error)
// without touching the transport; `--list-params` prints the declarations and exits.
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "tofpipe/runtime/config_error.hpp"
#include "tofpipe/runtime/parameters.hpp"

namespace tofpipe::runtime {

struct NodeOptions {
  std::string name;  ///< instance name (launch file `name:`), also the log tag
  std::string type;  ///< node type (`tofpipe_node_<type>`)
  Origin origin;     ///< the node's entry in the launch file; empty for the command line
  std::map<std::string, RawParameter, std::less<>> params;
  std::map<std::string, std::string, std::less<>> remap;
  std::string log_level;         ///< "" → TOFPIPE_LOG_LEVEL or info
  double status_period_s = 1.0;  ///< NodeStatus period [s]
  bool check_only = false;       ///< --check-params
  bool list_params = false;      ///< --list-params
};

/// Parses a node's argv. `node_type` is the compiled-in type (the default name). Throws
/// ConfigError naming the bad argument.
NodeOptions parse_node_arguments(std::string_view node_type, int argc, const char* const* argv);

/// The one-argument form the launcher passes after `--tofpipe-config`. Round-trips through
/// parse_node_arguments().
std::string encode_node_config(const NodeOptions& options);

}  // namespace tofpipe::runtime
