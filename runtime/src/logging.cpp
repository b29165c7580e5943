#include "tofpipe/runtime/logging.hpp"

#include <cstdlib>
#include <string>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "tofpipe/runtime/config_error.hpp"

namespace tofpipe::runtime {

std::shared_ptr<spdlog::logger> make_node_logger(std::string_view node_name,
                                                 std::string_view level) {
  std::string level_text(level);
  if (level_text.empty()) {
    const char* env = std::getenv("TOFPIPE_LOG_LEVEL");
    level_text = env != nullptr ? env : "info";
  }
  const auto parsed = spdlog::level::from_str(level_text);
  // from_str maps anything unknown to "off"; only accept "off" when it was asked for.
  if (parsed == spdlog::level::off && level_text != "off") {
    throw ConfigError(fmt::format(
        "log level '{}' is not one of trace, debug, info, warn, error, critical, off", level_text));
  }
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(std::string(node_name), sink);
  logger->set_pattern("%H:%M:%S.%e %^%L%$ [%n] %v");
  logger->set_level(parsed);
  logger->flush_on(spdlog::level::trace);
  spdlog::set_default_logger(logger);
  return logger;
}

}  // namespace tofpipe::runtime
