#include "cli_common.hpp"

#include <unistd.h>

#include <fmt/format.h>

#include "tofpipe/transport/runtime.hpp"

namespace tofpipe::cli {

void exit_with(int code) {
  throw CLI::RuntimeError(code);
}

void fail(const std::string& command, const std::string& text, int code) {
  fmt::print(stderr, "tofpipe {}: error: {}\n", command, text);
  exit_with(code);
}

void connect_to_roudi(const std::string& command) {
  transport::InitOptions options;
  options.app_name = fmt::format("tofpipe_{}_{}", command, ::getpid());
  for (char& c : options.app_name) {
    if (c == ' ') c = '_';
  }
  const transport::Status status = transport::init(options);
  if (!status.ok()) {
    fail(command, status.message(),
         status.code() == transport::TransportError::roudi_not_running
             ? runtime::kExitUnavailable
             : runtime::kExitRuntimeFailure);
  }
}

std::string format_bytes(std::uint64_t bytes) {
  if (bytes >= 1'000'000'000ULL) return fmt::format("{:.2f} GB", static_cast<double>(bytes) * 1e-9);
  if (bytes >= 1'000'000ULL) return fmt::format("{:.2f} MB", static_cast<double>(bytes) * 1e-6);
  if (bytes >= 1'000ULL) return fmt::format("{:.2f} kB", static_cast<double>(bytes) * 1e-3);
  return fmt::format("{} B", bytes);
}

}  // namespace tofpipe::cli
