// Where a node type's executable is: `tofpipe_node_<type>`, searched in order in
//   1. each directory of $TOFPIPE_NODE_PATH (colon-separated),
//   2. the directory of the running `tofpipe` binary (the build puts every node and tofpipe in
//      <build>/bin),
//   3. <that directory>/../lib/tofpipe (an installed tree).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace tofpipe::launcher {

/// The directories searched, in order (for error messages and `tofpipe doctor`).
std::vector<std::string> node_search_path();

/// The executable's absolute path, or nullopt.
std::optional<std::string> find_node_executable(const std::string& type);

/// Node types found on the search path (for "did you mean" lists), sorted.
std::vector<std::string> available_node_types();

/// Directory of the running executable (/proc/self/exe).
std::string self_directory();

}  // namespace tofpipe::launcher
