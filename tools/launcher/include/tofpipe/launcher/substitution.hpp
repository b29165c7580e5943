// Argument substitution in launch files (ROS 2 launch style), applied to every scalar:
//   $(arg name)           the value of launch argument `name` (error if undeclared)
//   $(env VAR)            environment variable VAR (error if unset)
//   $(env VAR default)    ... or `default` when unset
//   $(dirname)            absolute directory of the launch file being read
// Anything else inside $( ) is an error, as is an unterminated "$(". Errors name file:line.
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "tofpipe/runtime/config_error.hpp"

namespace tofpipe::launcher {

struct SubstitutionContext {
  const std::map<std::string, std::string, std::less<>>* args = nullptr;
  std::string launch_file_dir;
};

/// Returns `text` with every $(...) replaced. Throws runtime::ConfigError naming `origin`.
std::string substitute(std::string_view text, const SubstitutionContext& context,
                       const runtime::Origin& origin);

}  // namespace tofpipe::launcher
