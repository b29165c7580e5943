#include "tofpipe/launcher/supervisor.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>

#include <fmt/format.h>

#include "tofpipe/launcher/child_process.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/runtime/node_options.hpp"
#include "tofpipe/runtime/shutdown.hpp"

namespace tofpipe::launcher {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr std::size_t kMaxLine = 4096;  // a line longer than this is emitted in pieces

void write_all(int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return;
    }
    text.remove_prefix(static_cast<std::size_t>(n));
  }
}

// One pipe of one node: the fd, where its lines go, and the unfinished line.
struct Stream {
  int fd = -1;
  int target_fd = STDOUT_FILENO;
  std::string pending;
};

enum class State { running, waiting_restart, ended, gave_up };

struct Slot {
  const ResolvedNode* node = nullptr;
  State state = State::ended;
  pid_t pid = -1;
  Clock::time_point started{};
  Clock::time_point restart_at{};
  int rapid_failures = 0;  // consecutive
  Stream out;
  Stream err;
  std::string prefix;
};

std::string make_prefix(const std::string& name, std::size_t index, bool color) {
  if (!color) return fmt::format("[{}] ", name);
  static constexpr int kColors[] = {36, 33, 35, 32, 34, 31};
  return fmt::format("\033[{}m[{}]\033[0m ", kColors[index % std::size(kColors)], name);
}

void emit_lines(Stream& stream, const std::string& prefix, bool flush_all) {
  std::size_t start = 0;
  while (true) {
    const auto newline = stream.pending.find('\n', start);
    if (newline == std::string::npos) break;
    write_all(stream.target_fd, prefix + stream.pending.substr(start, newline - start + 1));
    start = newline + 1;
  }
  stream.pending.erase(0, start);
  if ((flush_all && !stream.pending.empty()) || stream.pending.size() > kMaxLine) {
    write_all(stream.target_fd, prefix + stream.pending + "\n");
    stream.pending.clear();
  }
}

// Reads what is available; closes the fd at EOF.
void pump(Stream& stream, const std::string& prefix) {
  if (stream.fd < 0) return;
  char buffer[8192];
  while (true) {
    const ssize_t n = ::read(stream.fd, buffer, sizeof buffer);
    if (n > 0) {
      stream.pending.append(buffer, static_cast<std::size_t>(n));
      emit_lines(stream, prefix, false);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EAGAIN) return;
    ::close(stream.fd);  // EOF or error
    stream.fd = -1;
    emit_lines(stream, prefix, true);
    return;
  }
}

}  // namespace

void launcher_say(const std::string& text) {
  write_all(STDERR_FILENO, "[launch] " + text + "\n");
}

std::vector<std::string> node_command_line(const ResolvedNode& node, bool check_only) {
  runtime::NodeOptions options;
  options.name = node.spec.name;
  options.type = node.spec.type;
  options.origin = node.spec.origin;
  options.params = node.spec.params;
  options.remap = node.spec.remap;
  std::vector<std::string> argv{node.executable, "--tofpipe-config",
                                runtime::encode_node_config(options)};
  if (check_only) argv.emplace_back("--check-params");
  return argv;
}

Supervisor::Supervisor(std::vector<ResolvedNode> nodes, SupervisorOptions options)
    : nodes_(std::move(nodes)), options_(options) {}

int Supervisor::run() {
  std::vector<Slot> slots(nodes_.size());
  outcomes_.assign(nodes_.size(), {});
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    slots[i].node = &nodes_[i];
    slots[i].prefix = make_prefix(nodes_[i].spec.name, i, options_.color);
    outcomes_[i].name = nodes_[i].spec.name;
  }
  int exit_code = runtime::kExitOk;
  bool stopping = false;
  bool killed = false;
  Clock::time_point kill_at{};

  auto start = [&](std::size_t i) {
    Slot& slot = slots[i];
    try {
      const ChildProcess child =
          spawn_child(node_command_line(*slot.node, false), slot.node->spec.env,
                      slot.node->spec.nice, slot.node->spec.idle_scheduling);
      slot.pid = child.pid;
      slot.out = Stream{child.stdout_fd, STDOUT_FILENO, {}};
      slot.err = Stream{child.stderr_fd, STDERR_FILENO, {}};
      slot.state = State::running;
      slot.started = Clock::now();
      ++outcomes_[i].starts;
      outcomes_[i].last_exit.clear();
      launcher_say(fmt::format("started {} (pid {}, {})", slot.node->spec.name, child.pid,
                               slot.node->executable));
    } catch (const std::exception& e) {
      launcher_say(fmt::format("cannot start {}: {}", slot.node->spec.name, e.what()));
      slot.state = State::gave_up;
      outcomes_[i].gave_up = true;
      exit_code = runtime::kExitNodeFailed;
    }
  };
  auto begin_stop = [&](const std::string& why) {
    if (stopping) return;
    stopping = true;
    launcher_say(fmt::format("stopping the graph: {}", why));
    for (auto& slot : slots) {
      if (slot.state == State::running) ::kill(-slot.pid, SIGTERM);
      if (slot.state == State::waiting_restart) slot.state = State::ended;
    }
    kill_at = Clock::now() + options_.grace_period;
  };

  for (std::size_t i = 0; i < slots.size(); ++i) start(i);

  while (true) {
    if (runtime::shutdown_requested()) {
      const int sig = runtime::shutdown_signal();
      begin_stop(sig != 0 ? fmt::format("received {}", ::strsignal(sig)) : "shutdown requested");
    }
    if (stopping && !killed && Clock::now() >= kill_at) {
      for (auto& slot : slots) {
        if (slot.state == State::running) {
          launcher_say(fmt::format("{} did not stop within {} ms: SIGKILL", slot.node->spec.name,
                                   options_.grace_period.count()));
          ::kill(-slot.pid, SIGKILL);
        }
      }
      killed = true;
    }

    // Wait for output, at most until the next timed event (restart, kill, 50 ms tick).
    std::vector<pollfd> fds;
    std::vector<Stream*> streams;
    std::vector<const std::string*> prefixes;
    for (auto& slot : slots) {
      for (Stream* s : {&slot.out, &slot.err}) {
        if (s->fd >= 0) {
          fds.push_back({s->fd, POLLIN, 0});
          streams.push_back(s);
          prefixes.push_back(&slot.prefix);
        }
      }
    }
    ::poll(fds.data(), fds.size(), 50);  // EINTR from SIGINT/SIGCHLD is fine: loop re-checks
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if ((fds[k].revents & (POLLIN | POLLHUP | POLLERR)) != 0) pump(*streams[k], *prefixes[k]);
    }

    // Reap exited nodes.
    for (std::size_t i = 0; i < slots.size(); ++i) {
      Slot& slot = slots[i];
      if (slot.state != State::running) continue;
      int status = 0;
      const pid_t r = ::waitpid(slot.pid, &status, WNOHANG);
      if (r != slot.pid) continue;
      pump(slot.out, slot.prefix);
      pump(slot.err, slot.prefix);
      // The pipes may stay open in a grandchild; the node is gone, so stop reading them.
      for (Stream* s : {&slot.out, &slot.err}) {
        if (s->fd >= 0) {
          ::close(s->fd);
          s->fd = -1;
          emit_lines(*s, slot.prefix, true);
        }
      }
      ::kill(-slot.pid, SIGKILL);  // leftovers of its process group, if any
      const std::string how = describe_wait_status(status);
      outcomes_[i].last_exit = how;
      const auto ran = std::chrono::duration_cast<milliseconds>(Clock::now() - slot.started);
      const std::string& name = slot.node->spec.name;
      slot.pid = -1;
      if (stopping) {
        slot.state = State::ended;
        launcher_say(fmt::format("{} {}", name, how));
        continue;
      }
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == runtime::kExitOk;
      const bool config_error =
          WIFEXITED(status) && WEXITSTATUS(status) == runtime::kExitUsageError;
      const RestartPolicy policy = slot.node->spec.restart;
      const bool restart = !config_error && (policy == RestartPolicy::always ||
                                             (policy == RestartPolicy::on_failure && !clean));
      if (config_error) {
        launcher_say(fmt::format("{} {} (configuration error): not restarting", name, how));
        slot.state = State::gave_up;
        outcomes_[i].gave_up = true;
        exit_code = runtime::kExitUsageError;
        begin_stop(fmt::format("{} rejected its configuration", name));
        continue;
      }
      if (!restart) {
        slot.state = State::ended;
        launcher_say(fmt::format("{} {} after {} ms (restart: {})", name, how, ran.count(),
                                 to_string(policy)));
        if (!clean) {
          exit_code = runtime::kExitNodeFailed;
          begin_stop(fmt::format("{} failed", name));
        }
        continue;
      }
      slot.rapid_failures = ran < options_.rapid_failure ? slot.rapid_failures + 1 : 1;
      if (slot.rapid_failures > slot.node->spec.max_restarts) {
        launcher_say(
            fmt::format("{} {} after {} ms; {} rapid failures in a row (max_restarts {}): "
                        "giving up",
                        name, how, ran.count(), slot.rapid_failures, slot.node->spec.max_restarts));
        slot.state = State::gave_up;
        outcomes_[i].gave_up = true;
        exit_code = runtime::kExitNodeFailed;
        begin_stop(fmt::format("{} keeps failing", name));
        continue;
      }
      const auto shift = std::min(slot.rapid_failures - 1, 20);
      const milliseconds delay =
          std::min<milliseconds>(options_.backoff_initial * (1LL << shift), options_.backoff_max);
      slot.state = State::waiting_restart;
      slot.restart_at = Clock::now() + delay;
      launcher_say(fmt::format("{} {} after {} ms; restarting in {} ms (restart {} of at most {})",
                               name, how, ran.count(), delay.count(), slot.rapid_failures,
                               slot.node->spec.max_restarts));
    }

    // Restarts that are due.
    if (!stopping) {
      for (std::size_t i = 0; i < slots.size(); ++i) {
        if (slots[i].state == State::waiting_restart && Clock::now() >= slots[i].restart_at) {
          start(i);
        }
      }
    }

    const bool any_alive = std::any_of(slots.begin(), slots.end(), [](const Slot& s) {
      return s.state == State::running || s.state == State::waiting_restart;
    });
    if (!any_alive) break;
  }
  return exit_code;
}

}  // namespace tofpipe::launcher
