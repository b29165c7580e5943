// Configuration errors found at start-up (launch file, parameters, command line). Setup code
// throws them; nothing on a per-frame path does. The message already names the file, line, node,
// field and value, so the catcher prints it as is and exits with kExitUsageError.
#pragma once

#include <stdexcept>
#include <string>

namespace tofpipe::runtime {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where a setting came from: "launch/demo.yaml:12" or "<command line>".
struct Origin {
  std::string file;  ///< launch file path, empty for the command line
  int line = 0;      ///< 1-based; 0 when unknown

  std::string to_string() const {
    if (file.empty()) return "<command line>";
    return line > 0 ? file + ":" + std::to_string(line) : file;
  }
};

}  // namespace tofpipe::runtime
