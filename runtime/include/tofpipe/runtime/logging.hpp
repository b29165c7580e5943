// Logging tagged with the node name (spdlog). Lines go to stderr, unbuffered, so the launcher
// sees them at once and can prefix them; level from --log-level or TOFPIPE_LOG_LEVEL.
#pragma once

#include <memory>
#include <string_view>

#include <spdlog/logger.h>

namespace tofpipe::runtime {

/// A logger named `node_name`, pattern "HH:MM:SS.mmm L [node_name] message"; also installed as
/// spdlog's default logger so free spdlog::info() calls carry the tag too.
/// `level` is one of trace, debug, info, warn, error, critical, off ("" → TOFPIPE_LOG_LEVEL or
/// info). Throws ConfigError for an unknown level.
std::shared_ptr<spdlog::logger> make_node_logger(std::string_view node_name,
                                                 std::string_view level = {});

}  // namespace tofpipe::runtime
