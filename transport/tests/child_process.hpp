// Test helper: start a helper executable as a child process (fork/exec), wait for it with a
// timeout, signal it; read the line-oriented report files the helpers write.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace tofpipe::transport::testing {

class ChildProcess {
 public:
  /// Starts argv[0] with argv; stdout/stderr go to `output_path` if given.
  ChildProcess(std::vector<std::string> argv, const std::string& output_path = {}) {
    std::vector<char*> raw;
    for (auto& arg : argv) raw.push_back(arg.data());
    raw.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      if (!output_path.empty()) {
        const int fd = ::open(output_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
          ::dup2(fd, STDOUT_FILENO);
          ::dup2(fd, STDERR_FILENO);
          ::close(fd);
        }
      }
      ::execv(raw[0], raw.data());
      ::_exit(127);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      (void)wait(std::chrono::seconds{5});
    }
  }

  pid_t pid() const { return pid_; }
  bool running() {
    if (exited_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = status;
      return false;
    }
    return true;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  /// The wait status once the child exits within `timeout`, nullopt otherwise.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds{5});
    }
    return status_;
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

inline bool exited_cleanly(const std::optional<int>& status) {
  return status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0;
}

/// Lines of `path` whose first word is `tag`, split into words.
inline std::vector<std::vector<std::string>> report_lines(const std::string& path,
                                                          const std::string& tag) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream file(path);
  std::string line;
  while (std::getline(file, line)) {
    std::istringstream words(line);
    std::vector<std::string> row;
    for (std::string word; words >> word;) row.push_back(word);
    if (!row.empty() && row[0] == tag) rows.push_back(std::move(row));
  }
  return rows;
}

/// The value after `key` on the (last) line tagged `tag`, e.g. value(p, "received", "gaps").
inline std::optional<double> report_value(const std::string& path, const std::string& tag,
                                          const std::string& key) {
  auto rows = report_lines(path, tag);
  if (rows.empty()) return std::nullopt;
  const auto& row = rows.back();
  if (key == tag && row.size() > 1) return std::stod(row[1]);
  for (std::size_t i = 0; i + 1 < row.size(); ++i) {
    if (row[i] == key) return std::stod(row[i + 1]);
  }
  return std::nullopt;
}

inline std::string read_file(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

/// A fresh scratch directory under /tmp for one test's report files.
inline std::string scratch_dir(const std::string& name) {
  std::string templ = "/tmp/tofpipe_" + name + "_XXXXXX";
  const char* dir = ::mkdtemp(templ.data());
  return dir == nullptr ? std::string{"/tmp"} : std::string{dir};
}

}  // namespace tofpipe::transport::testing
