#include "tofpipe/runtime/shutdown.hpp"

#include <atomic>
#include <csignal>
#include <ctime>

namespace tofpipe::runtime {
namespace {

std::atomic<int> g_shutdown_signal{0};  // 0: none; -1: requested in-process; else the signal
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_shutdown_signal(int signal_number) {
  int expected = 0;
  g_shutdown_signal.compare_exchange_strong(expected, signal_number);
}

}  // namespace

void install_shutdown_handlers() {
  struct sigaction action {};
  action.sa_handler = on_shutdown_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR and the loop re-checks
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

bool shutdown_requested() noexcept {
  return g_shutdown_signal.load() != 0;
}

int shutdown_signal() noexcept {
  const int s = g_shutdown_signal.load();
  return s > 0 ? s : 0;
}

void request_shutdown() noexcept {
  int expected = 0;
  g_shutdown_signal.compare_exchange_strong(expected, -1);
}

void reset_shutdown_request() noexcept {
  g_shutdown_signal.store(0);
}

bool sleep_until_or_shutdown(std::chrono::steady_clock::time_point deadline) noexcept {
  using namespace std::chrono;
  constexpr auto kSlice = milliseconds(20);
  while (!shutdown_requested()) {
    const auto now = steady_clock::now();
    if (now >= deadline) return true;
    const auto wait = std::min<steady_clock::duration>(deadline - now, kSlice);
    const auto ns = duration_cast<nanoseconds>(wait).count();
    timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    nanosleep(&ts, nullptr);  // EINTR on a signal: loop and re-check the flag
  }
  return false;
}

}  // namespace tofpipe::runtime
