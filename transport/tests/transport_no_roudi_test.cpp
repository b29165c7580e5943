// Trap (a): without RouDi, iceoryx's registration waits 60 s and aborts. The transport must
// fail after its own 1.5 s wait (InitOptions::roudi_wait) with a message that says what to do.
#include <gtest/gtest.h>

#include <chrono>

#include "child_process.hpp"
#include "tofpipe/transport/transport.hpp"

namespace tofpipe::transport {
namespace {

using namespace std::chrono_literals;

TEST(TransportNoRoudi, InitFailsAfterItsOwnWaitNotIceoryxs60sWithAClearMessage) {
  if (roudi_running()) {
    GTEST_SKIP() << "a RouDi not started by this test is running; cannot test its absence";
  }
  const auto start = std::chrono::steady_clock::now();
  Status status = init({.app_name = "transport_no_roudi_test"});
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(status.code(), TransportError::roudi_not_running);
  EXPECT_NE(status.message().find("iox-roudi is not running"), std::string::npos)
      << status.message();
  EXPECT_NE(status.message().find("iox-roudi -c config/roudi.toml"), std::string::npos);
  EXPECT_NE(status.message().find("tofpipe launch"), std::string::npos);
  // The bound is the configured wait (1.5 s) against iceoryx's own 60 s; the slack covers a
  // loaded CI machine, so this catches the 60 s wait, not a slow scheduler.
  EXPECT_LT(elapsed, 10s);
  EXPECT_NE(status.message().find("within 1500 ms"), std::string::npos) << status.message();
  EXPECT_FALSE(initialized());

  // Nothing can be created before init succeeds, and it says so instead of hanging.
  auto publisher = detail::PublisherCore::create("/test/no_roudi", {"T", 1, 1, 8, 8}, {});
  EXPECT_EQ(publisher.code(), TransportError::runtime_not_initialized);
}

TEST(TransportNoRoudi, AHelperProcessExitsInsteadOfHangingAndPrintsWhy) {
  if (roudi_running()) GTEST_SKIP() << "a RouDi not started by this test is running";
  const std::string dir = testing::scratch_dir("no_roudi");
  testing::ChildProcess child({TRANSPORT_TEST_NODE, "pub", "topic=/test/no_roudi"},
                              dir + "/out.log");
  // A hang (iceoryx's 60 s registration wait) fails the 20 s wait; process start under ASan on
  // a loaded CI takes seconds, so wall time itself is not asserted.
  const auto status = child.wait(20s);
  ASSERT_TRUE(status.has_value()) << "the process hangs without RouDi";
  EXPECT_TRUE(WIFEXITED(*status));
  EXPECT_EQ(WEXITSTATUS(*status), 4);
  EXPECT_NE(testing::read_file(dir + "/out.log").find("iox-roudi is not running"),
            std::string::npos)
      << testing::read_file(dir + "/out.log");
}

TEST(TransportNoRoudi, RoudiProcessStartsAndStopsOneRoudi) {
  if (roudi_running()) GTEST_SKIP() << "a RouDi not started by this test is running";
  const auto start = std::chrono::steady_clock::now();
  auto roudi = RoudiProcess::ensure_running();
  ASSERT_TRUE(roudi) << roudi.error().message();
  std::printf(
      "[roudi] ready after %.0f ms\n",
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  EXPECT_TRUE(roudi->owns_child());
  EXPECT_TRUE(roudi_running());
  // A second ensure_running shares the running RouDi instead of starting another.
  auto second = RoudiProcess::ensure_running();
  ASSERT_TRUE(second);
  EXPECT_FALSE(second->owns_child());
  EXPECT_TRUE(second->stop());  // a no-op: it owns nothing
  EXPECT_TRUE(roudi_running());
  EXPECT_TRUE(roudi->stop());
  EXPECT_FALSE(roudi_running());
}

TEST(TransportNoRoudi, MissingConfigIsAConfigError) {
  if (roudi_running()) GTEST_SKIP() << "a RouDi not started by this test is running";
  auto roudi = RoudiProcess::ensure_running({.config_path = "/nonexistent/roudi.toml"});
  ASSERT_FALSE(roudi);
  EXPECT_EQ(roudi.code(), TransportError::config_error);
  EXPECT_NE(roudi.error().detail.find("/nonexistent/roudi.toml"), std::string::npos);
}

}  // namespace
}  // namespace tofpipe::transport
