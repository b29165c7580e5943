// Shared by the `tofpipe` subcommands: how a subcommand ends with an exit code, how it talks to
// RouDi, and how it formats numbers. Exit codes: tofpipe/runtime/exit_code.hpp (the same for
// every subcommand, the launcher and the nodes).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "tofpipe/runtime/exit_code.hpp"

namespace tofpipe::cli {

/// Ends the running subcommand with `code`. CLI11 carries it out of App::parse() as a
/// CLI::RuntimeError, which main() turns into the process exit code (0 included).
[[noreturn]] void exit_with(int code);

/// Prints "tofpipe <command>: error: <text>" to stderr and ends with `code`.
[[noreturn]] void fail(const std::string& command, const std::string& text, int code);

/// Registers this process with RouDi as "tofpipe_<command>_<pid>"; ends with kExitUnavailable
/// (RouDi not running, within 2 s) or kExitRuntimeFailure on other errors.
void connect_to_roudi(const std::string& command);

/// "1.23 MB", "512 B".
std::string format_bytes(std::uint64_t bytes);

void add_launch_command(CLI::App& root);
void add_topic_command(CLI::App& root);
void add_node_command(CLI::App& root);
void add_doctor_command(CLI::App& root);

}  // namespace tofpipe::cli
