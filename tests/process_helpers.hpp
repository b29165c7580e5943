// Helpers of the multi-process tests: run the built `tofpipe` to completion, or start it in the
// background and watch its output.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>

#include "tofpipe/launcher/child_process.hpp"

namespace tofpipe::testing {

inline std::string tofpipe_binary() {
  return std::string(TOFPIPE_BINARY_DIR) + "/bin/tofpipe";
}
inline std::string source_path(const std::string& relative) {
  return std::string(TOFPIPE_SOURCE_DIR) + "/" + relative;
}

/// Runs `tofpipe args...` to completion (killed after `timeout`).
inline launcher::CapturedRun run_tofpipe(
    std::vector<std::string> args, std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
  args.insert(args.begin(), tofpipe_binary());
  return launcher::run_and_capture(args, {}, timeout);
}

/// The numbers written between `before` and `after` anywhere in `text` ("received 12 frames on"
/// with before "received ", after " frames on" gives 12), in order.
inline std::vector<double> numbers_between(const std::string& text, const std::string& before,
                                           const std::string& after) {
  std::vector<double> out;
  for (std::size_t pos = text.find(before); pos != std::string::npos;
       pos = text.find(before, pos + 1)) {
    const std::size_t start = pos + before.size();
    std::size_t end = start;
    while (end < text.size() &&
           (std::isdigit(static_cast<unsigned char>(text[end])) != 0 || text[end] == '.')) {
      ++end;
    }
    if (end == start || text.compare(end, after.size(), after) != 0) continue;
    out.push_back(std::stod(text.substr(start, end - start)));
  }
  return out;
}

/// True if `pid` no longer runs (absent, or a zombie nobody has reaped yet).
inline bool process_gone(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, command, state;
  if (!(stat >> pid_field >> command >> state)) return true;
  return state == "Z" || state == "X";
}

/// A `tofpipe` process in the background; a thread collects its stdout and stderr.
class BackgroundTofpipe {
 public:
  explicit BackgroundTofpipe(std::vector<std::string> args) {
    args.insert(args.begin(), tofpipe_binary());
    child_ = launcher::spawn_child(args, {});
    reader_ = std::thread([this] { read_loop(); });
  }
  ~BackgroundTofpipe() {
    if (!exited_) {
      ::kill(child_.pid, SIGKILL);
      wait_exit(std::chrono::seconds(5));
    }
    if (reader_.joinable()) reader_.join();
  }
  pid_t pid() const { return child_.pid; }
  std::string output() const {
    std::lock_guard lock(mutex_);
    return output_;
  }
  /// Waits until `done(output)` holds; false on timeout.
  bool wait_until(const std::function<bool(const std::string&)>& done,
                  std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done(output())) {
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }
  /// Waits for the process to exit; returns its exit code, or -1 (signal / timeout).
  int wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exited_) {
      int status = 0;
      if (::waitpid(child_.pid, &status, WNOHANG) == child_.pid) {
        exited_ = true;
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return exit_code_;
  }
  /// The node pids the launcher reported ("[launch] started <name> (pid <pid>").
  std::vector<pid_t> started_pids() const {
    std::vector<pid_t> pids;
    const std::string text = output();
    for (std::size_t pos = text.find("[launch] started "); pos != std::string::npos;
         pos = text.find("[launch] started ", pos + 1)) {
      const std::size_t line_end = text.find('\n', pos);
      const std::size_t pid_at = text.find(" (pid ", pos);
      if (pid_at == std::string::npos || pid_at > line_end) continue;  // "started iox-roudi"
      pids.push_back(static_cast<pid_t>(std::stoi(text.substr(pid_at + 6))));
    }
    return pids;
  }

 private:
  void read_loop() {
    pollfd fds[2] = {{child_.stdout_fd, POLLIN, 0}, {child_.stderr_fd, POLLIN, 0}};
    int open = 2;
    while (open > 0) {
      if (::poll(fds, 2, 100) < 0) continue;
      for (auto& p : fds) {
        if (p.fd < 0 || (p.revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
        char buffer[4096];
        const ssize_t n = ::read(p.fd, buffer, sizeof buffer);
        if (n > 0) {
          std::lock_guard lock(mutex_);
          output_.append(buffer, static_cast<std::size_t>(n));
        } else if (n == 0 || errno != EAGAIN) {
          ::close(p.fd);
          p.fd = -1;
          --open;
        }
      }
    }
  }

  launcher::ChildProcess child_;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::string output_;
  bool exited_ = false;
  int exit_code_ = -1;
};

}  // namespace tofpipe::testing
