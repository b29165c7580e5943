// RouDi probing and child-process control. No iceoryx headers: RouDi is probed through its unix
// domain socket, so this works (and answers fast) when no RouDi runs — iceoryx's own runtime
// registration would wait 60 s and abort.
#include "tofpipe/transport/roudi.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#ifndef TOFPIPE_DEFAULT_ROUDI_CONFIG
#error "TOFPIPE_DEFAULT_ROUDI_CONFIG must be defined by transport/CMakeLists.txt"
#endif

namespace tofpipe::transport {
namespace {

using Clock = std::chrono::steady_clock;

std::string describe_exit(int wait_status) {
  if (WIFEXITED(wait_status))
    return "exited with status " + std::to_string(WEXITSTATUS(wait_status));
  if (WIFSIGNALED(wait_status)) {
    return std::string{"was killed by signal "} + strsignal(WTERMSIG(wait_status));
  }
  return "stopped";
}

// Non-blocking reap: true (and the status) if the child has exited.
bool child_exited(pid_t pid, int& wait_status) {
  const pid_t reaped = ::waitpid(pid, &wait_status, WNOHANG);
  return reaped == pid || (reaped < 0 && errno == ECHILD);
}

}  // namespace

bool roudi_running() noexcept {
  // iceoryx 2.0 RouDi binds a SOCK_DGRAM unix socket at /tmp/roudi. connect() on a datagram
  // socket succeeds only if a socket is bound there; a stale file left by a killed RouDi gives
  // ECONNREFUSED. Never blocks.
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, kRoudiSocketPath, sizeof(address.sun_path) - 1);
  const int rc = ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address));
  ::close(fd);
  return rc == 0;
}

bool wait_for_roudi(std::chrono::milliseconds timeout) noexcept {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    if (roudi_running()) return true;
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds{10});
  }
}

std::string default_roudi_config_path() {
  if (const char* env = std::getenv("TOFPIPE_ROUDI_CONFIG"); env != nullptr && *env != '\0') {
    return env;
  }
  return TOFPIPE_DEFAULT_ROUDI_CONFIG;
}

RoudiProcess::RoudiProcess(RoudiProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)), owner_(std::exchange(other.owner_, -1)) {}

RoudiProcess& RoudiProcess::operator=(RoudiProcess&& other) noexcept {
  if (this != &other) {
    (void)stop();
    pid_ = std::exchange(other.pid_, -1);
    owner_ = std::exchange(other.owner_, -1);
  }
  return *this;
}

RoudiProcess::~RoudiProcess() {
  (void)stop();
}

Result<RoudiProcess> RoudiProcess::ensure_running(const RoudiOptions& options) {
  if (roudi_running()) return RoudiProcess{};

  const std::string config =
      options.config_path.empty() ? default_roudi_config_path() : options.config_path;
  struct stat info {};
  if (::stat(config.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    return Error{TransportError::config_error, "RouDi config '" + config + "' does not exist"};
  }
  const std::string kill_delay = std::to_string(options.kill_delay_s);
  std::vector<std::string> args{options.executable, "-c", config,    "-l",
                                options.log_level,  "-k", kill_delay};
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);

  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    return Error{TransportError::spawn_failed, std::string{"fork failed: "} + std::strerror(errno)};
  }
  if (pid == 0) {
    // The RouDi dies with the process that started it (a crashed test or launcher must not leave
    // a RouDi holding the host's only RouDi slot with stale state).
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    ::setpgid(0, 0);  // Ctrl-C to the terminal's group reaches the launcher, which stops RouDi
    ::execvp(argv[0], argv.data());
    const char* text = "tofpipe: cannot exec iox-roudi\n";
    (void)!::write(STDERR_FILENO, text, std::strlen(text));
    ::_exit(127);
  }

  const auto deadline = Clock::now() + options.ready_timeout;
  while (true) {
    int wait_status = 0;
    if (child_exited(pid, wait_status)) {
      if (roudi_running()) return RoudiProcess{};  // another process won the race: share it
      return Error{TransportError::spawn_failed,
                   "'" + options.executable + " -c " + config + "' " + describe_exit(wait_status) +
                       " before accepting connections (is iceoryx installed? another RouDi's "
                       "lock /tmp/iox-unique-roudi.lock?)"};
    }
    if (roudi_running()) return RoudiProcess{pid};
    if (Clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &wait_status, 0);
      return Error{TransportError::timeout,
                   "iox-roudi did not accept connections on " + std::string{kRoudiSocketPath} +
                       " within " + std::to_string(options.ready_timeout.count()) + " ms"};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds{5});
  }
}

Status RoudiProcess::stop(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return Status::success();
  if (owner_ != ::getpid()) {  // a forked copy of the handle: the RouDi is not ours to stop
    pid_ = -1;
    return Status::success();
  }
  const pid_t pid = std::exchange(pid_, -1);
  ::kill(pid, SIGTERM);
  const auto deadline = Clock::now() + timeout;
  int wait_status = 0;
  while (!child_exited(pid, wait_status)) {
    if (Clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &wait_status, 0);
      return make_status(TransportError::timeout,
                         "iox-roudi (pid " + std::to_string(pid) + ") ignored SIGTERM for " +
                             std::to_string(timeout.count()) + " ms and was killed");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds{5});
  }
  return Status::success();
}

}  // namespace tofpipe::transport
