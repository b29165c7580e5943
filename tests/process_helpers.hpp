// Helpers of the multi-process tests: run the built `tofpipe` to completion, or start it in the
// background and watch its output.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <mutex>
#include <regex>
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
  /// Waits until the output matches `pattern` (ECMAScript regex); returns the match or "".
  std::smatch wait_for(const std::string& pattern, std::chrono::milliseconds timeout) {
    const std::regex re(pattern);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      {
        std::lock_guard lock(mutex_);
        snapshot_ = output_;
      }
      std::smatch match;
      if (std::regex_search(snapshot_, match, re)) return match;
      if (std::chrono::steady_clock::now() >= deadline) return {};
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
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
    const std::regex re(R"(\[launch\] started \w+ \(pid (\d+))");
    for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it) {
      pids.push_back(static_cast<pid_t>(std::stoi((*it)[1])));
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
  std::string snapshot_;
  bool exited_ = false;
  int exit_code_ = -1;
};

}  // namespace tofpipe::testing
