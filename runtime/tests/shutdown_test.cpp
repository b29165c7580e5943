#include "tofpipe/runtime/shutdown.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <thread>

namespace tofpipe::runtime {
namespace {

using namespace std::chrono_literals;

TEST(Shutdown, SigtermAndSigintSetTheFlag) {
  install_shutdown_handlers();
  for (int sig : {SIGTERM, SIGINT}) {
    reset_shutdown_request();
    EXPECT_FALSE(shutdown_requested());
    std::raise(sig);
    EXPECT_TRUE(shutdown_requested());
    EXPECT_EQ(shutdown_signal(), sig);
  }
  reset_shutdown_request();
}

TEST(Shutdown, SleepWakesEarlyOnASignal) {
  install_shutdown_handlers();
  reset_shutdown_request();
  std::thread killer([] {
    std::this_thread::sleep_for(50ms);
    std::raise(SIGTERM);
  });
  const auto start = std::chrono::steady_clock::now();
  const bool slept_fully = sleep_until_or_shutdown(start + 10s);
  const auto waited = std::chrono::steady_clock::now() - start;
  killer.join();
  EXPECT_FALSE(slept_fully);
  EXPECT_LT(waited, 2s);  // the 2 s stop bound of the launcher depends on this
  reset_shutdown_request();
}

TEST(Shutdown, SleepRunsToTheDeadlineWithoutASignal) {
  reset_shutdown_request();
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(sleep_until_or_shutdown(start + 30ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 30ms);
}

TEST(Shutdown, InProcessRequestHasNoSignal) {
  reset_shutdown_request();
  request_shutdown();
  EXPECT_TRUE(shutdown_requested());
  EXPECT_EQ(shutdown_signal(), 0);
  reset_shutdown_request();
}

}  // namespace
}  // namespace tofpipe::runtime
