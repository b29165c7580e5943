// Multi-process tests with a real RouDi: a talker → listener graph from a launch file through
// the real shared-memory transport; the CLI sees its topics and nodes; the launcher restarts a
// crashed node and the stream resumes; Ctrl-C stops the whole graph on SIGTERM (no SIGKILL
// escalation) with no orphans. The fixture starts RouDi if none runs and stops only what it
// started.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "process_helpers.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/transport/roudi.hpp"

namespace tofpipe::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

class LaunchGraph : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto roudi = transport::RoudiProcess::ensure_running();
    ASSERT_TRUE(roudi.has_value()) << roudi.error().message();
    roudi_ = new transport::RoudiProcess(std::move(roudi).value());
  }
  static void TearDownTestSuite() {
    if (roudi_ != nullptr && roudi_->owns_child()) roudi_->stop();
    delete roudi_;
    roudi_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(transport::roudi_running()) << "RouDi went away (another test run stopped it?)";
    dir_ = fs::temp_directory_path() /
           ("tofpipe_launch_graph_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // A topic of this test run only, so concurrent graphs on the host do not mix.
    topic_ = "/it" + std::to_string(::getpid()) + "/moments";
  }
  void TearDown() override { fs::remove_all(dir_); }

  static void expect_all_gone(const std::vector<pid_t>& pids) {
    for (const pid_t pid : pids) {
      bool gone = false;
      for (int i = 0; i < 100 && !gone; ++i) {
        gone = process_gone(pid);
        if (!gone) std::this_thread::sleep_for(20ms);
      }
      EXPECT_TRUE(gone) << "node process " << pid << " outlived the launcher";
    }
  }

  static transport::RoudiProcess* roudi_;
  fs::path dir_;
  std::string topic_;
};
transport::RoudiProcess* LaunchGraph::roudi_ = nullptr;

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

TEST_F(LaunchGraph, DemoGraphDeliversFramesAndCtrlCStopsItCleanly) {
  BackgroundTofpipe launch(
      {"launch", source_path("launch/demo.yaml"), "--no-color", "rate_hz:=50", "topic:=" + topic_});
  // Frames arrive at the listener, read in place from shared memory, payload intact.
  ASSERT_TRUE(launch.wait_until(
      [](const std::string& out) {
        return out.find("first frame 160x120 m=8 seq ") != std::string::npos &&
               out.find(" read in place at /dev/shm/") != std::string::npos;
      },
      15s))
      << launch.output();
  ASSERT_TRUE(launch.wait_until(
      [](const std::string& out) {
        const auto counts = numbers_between(out, "received ", " frames on ");
        return !counts.empty() && counts.back() >= 10;
      },
      10s))
      << launch.output();

  // The CLI sees the graph while it runs.
  const auto topics = run_tofpipe({"topic", "list"});
  EXPECT_EQ(topics.exit_code, runtime::kExitOk) << topics.output;
  EXPECT_CONTAINS(topics.output, topic_ + "\n");
  EXPECT_CONTAINS(topics.output, "/tofpipe/status/talker\n");
  EXPECT_CONTAINS(topics.output, "/tofpipe/status/listener\n");
  const auto nodes = run_tofpipe({"node", "list"});
  EXPECT_EQ(nodes.exit_code, runtime::kExitOk) << nodes.output;
  EXPECT_CONTAINS(nodes.output, "talker");
  EXPECT_CONTAINS(nodes.output, "listener");
  EXPECT_CONTAINS(nodes.output, "running");
  EXPECT_CONTAINS(nodes.output, "pub " + topic_);
  EXPECT_CONTAINS(nodes.output, "sub " + topic_);
  const auto hz = run_tofpipe({"topic", "hz", topic_, "--duration", "2.5"});
  EXPECT_EQ(hz.exit_code, runtime::kExitOk) << hz.output;
  // 50 Hz publisher: the measured rate is within 20 % (a loaded 2-core machine).
  const auto rates = numbers_between(hz.output, topic_ + ": ", " Hz");
  ASSERT_FALSE(rates.empty()) << hz.output;
  EXPECT_NEAR(rates.back(), 50.0, 10.0) << hz.output;
  const auto echo = run_tofpipe({"topic", "echo", topic_, "-n", "2"});
  EXPECT_EQ(echo.exit_code, runtime::kExitOk) << echo.output;
  EXPECT_CONTAINS(echo.output, "type: MomentFrame v1");
  EXPECT_CONTAINS(echo.output, "header: sequence");
  EXPECT_CONTAINS(echo.output, "frame_id 'camera0_optical'");
  EXPECT_CONTAINS(echo.output, "moments: 160x120 m=8");
  EXPECT_LT(echo.output.size(), 4000u) << "echo prints headers, not pixels";

  // Ctrl-C: the whole graph stops within the grace period, cleanly, and no node outlives the
  // launcher.
  const auto node_pids = launch.started_pids();
  ASSERT_EQ(node_pids.size(), 2u) << launch.output();
  const auto interrupted = std::chrono::steady_clock::now();
  ::kill(launch.pid(), SIGINT);
  const int code = launch.wait_exit(5s);
  const auto stop_took = std::chrono::steady_clock::now() - interrupted;
  EXPECT_EQ(code, runtime::kExitOk) << launch.output();
  // Every node stopped on SIGTERM by itself (no escalation after the 1.5 s grace period): that is
  // the stop bound. Wall time is printed, not asserted (ASan on a loaded CI); 10 s catches a hang.
  EXPECT_EQ(launch.output().find("SIGKILL"), std::string::npos) << launch.output();
  EXPECT_LT(stop_took, 10s) << launch.output();
  std::printf("Ctrl-C to launcher exit: %.0f ms\n",
              std::chrono::duration<double, std::milli>(stop_took).count());
  expect_all_gone(node_pids);
  const std::string out = launch.output();
  EXPECT_CONTAINS(out, "[launch] stopping the graph: received Interrupt");
  EXPECT_CONTAINS(out, "[talker]");
  EXPECT_CONTAINS(out, "[listener]");
  EXPECT_CONTAINS(out, ", 0 payload errors");
  EXPECT_EQ(out.find("SIGKILL"), std::string::npos) << "nodes stop on SIGTERM, no kill needed";
}

TEST_F(LaunchGraph, CrashedTalkerIsRestartedAndTheStreamResumes) {
  // The talker aborts after 20 frames each life; the launcher restarts it twice, then gives up.
  const std::string path = (dir_ / "crash.yaml").string();
  std::ofstream(path) << "include:\n"
                         "  - file: "
                      << source_path("launch/include/talker.yaml")
                      << "\n"
                         "    args: {topic: "
                      << topic_
                      << ", rate_hz: 50, crash_after_frames: 20,"
                         " max_restarts: 2}\n"
                         "nodes:\n"
                         "  - name: listener\n"
                         "    type: test_listener\n"
                         "    remap: {moments: "
                      << topic_ << "}\n";
  BackgroundTofpipe launch({"launch", path, "--no-color"});
  const int code = launch.wait_exit(40s);
  const std::string out = launch.output();
  EXPECT_EQ(code, runtime::kExitNodeFailed) << out;
  EXPECT_CONTAINS(out, "[talker] ");
  EXPECT_CONTAINS(out, "crash_after_frames = 20: aborting on purpose");
  EXPECT_CONTAINS(out, "[launch] talker killed by signal 6");
  EXPECT_CONTAINS(out, "restarting in 250 ms (restart 1 of at most 2)");
  EXPECT_CONTAINS(out, "restarting in 500 ms (restart 2 of at most 2)");
  EXPECT_CONTAINS(out, "giving up");
  // Three talker lives (and one listener): four starts.
  EXPECT_EQ(launch.started_pids().size(), 4u) << out;
  // The listener kept running across the restarts and got frames from more than one talker
  // life (each life publishes 20).
  const auto totals = numbers_between(out, "received ", " frames in total, 0 payload errors");
  ASSERT_EQ(totals.size(), 1u) << out;
  EXPECT_GT(totals[0], 20) << out;
  expect_all_gone(launch.started_pids());
}

TEST_F(LaunchGraph, SlowListenerDropsAreCountedExactlyAndTheTalkerKeepsItsRate) {
  // Talker at 50 Hz; the listener needs 40 ms per frame (25 Hz) with a queue of 1, so about half
  // the frames are dropped. It leaves after 40 frames; its NodeStatus drop count must equal the
  // sequence numbers it never saw.
  const std::string path = (dir_ / "slow.yaml").string();
  std::ofstream(path) << "include:\n"
                         "  - file: "
                      << source_path("launch/include/talker.yaml")
                      << "\n"
                         "    args: {topic: "
                      << topic_
                      << ", rate_hz: 50}\n"
                         "nodes:\n"
                         "  - name: listener\n"
                         "    type: test_listener\n"
                         "    params: {work_ms: 40, queue_capacity: 1, exit_after_frames: 40}\n"
                         "    remap: {moments: "
                      << topic_ << "}\n";
  BackgroundTofpipe launch({"launch", path, "--no-color"});
  ASSERT_TRUE(launch.wait_until(
      [](const std::string& out) { return out.find(" frames in total, ") != std::string::npos; },
      30s))
      << launch.output();
  // The publisher was not slowed down by its slow subscriber.
  const auto nodes = run_tofpipe({"node", "list"});
  const auto rates = numbers_between(nodes.output, " ", " Hz  msgs");
  ASSERT_FALSE(rates.empty()) << nodes.output;
  EXPECT_NEAR(rates.back(), 50.0, 10.0) << nodes.output;
  ::kill(launch.pid(), SIGINT);
  EXPECT_EQ(launch.wait_exit(5s), runtime::kExitOk) << launch.output();
  const std::string out = launch.output();
  const auto received = numbers_between(out, "received ", " frames in total, 0 payload errors");
  const auto first = numbers_between(out, "sequences ", " to ");
  const auto last = numbers_between(out, " to ", ", ");
  const auto dropped = numbers_between(out, ", ", " dropped");
  ASSERT_EQ(received.size(), 1u) << out;
  ASSERT_EQ(first.size(), 1u) << out;
  ASSERT_EQ(dropped.size(), 1u) << out;
  ASSERT_FALSE(last.empty()) << out;
  EXPECT_EQ(received[0], 40.0);
  EXPECT_EQ(dropped[0], last.back() - first[0] + 1.0 - received[0]) << out;
  EXPECT_GT(dropped[0], 10.0) << out;  // about 40 of ~80 published
  std::printf("slow listener: received %.0f, sequences %.0f..%.0f, dropped %.0f\n", received[0],
              first[0], last.back(), dropped[0]);
}

TEST_F(LaunchGraph, KillingTheLauncherLeavesNoOrphans) {
  BackgroundTofpipe launch(
      {"launch", source_path("launch/demo.yaml"), "--no-color", "topic:=" + topic_});
  ASSERT_TRUE(launch.wait_until(
      [](const std::string& out) {
        return out.find("[listener] ") != std::string::npos &&
               out.find("I [listener] running") != std::string::npos;
      },
      15s))
      << launch.output();
  const auto node_pids = launch.started_pids();
  ASSERT_EQ(node_pids.size(), 2u);
  ::kill(launch.pid(), SIGKILL);  // no chance to clean up: PR_SET_PDEATHSIG must do it
  launch.wait_exit(5s);
  expect_all_gone(node_pids);
}

TEST_F(LaunchGraph, LauncherStartsRoudiWhenNoneRunsAndStopsOnlyThat) {
  if (!roudi_->owns_child()) {
    GTEST_SKIP() << "a RouDi this test did not start is running; it must not be stopped";
  }
  ASSERT_TRUE(roudi_->stop().ok());
  ASSERT_FALSE(transport::roudi_running());
  {
    BackgroundTofpipe launch(
        {"launch", source_path("launch/demo.yaml"), "--no-color", "topic:=" + topic_});
    ASSERT_TRUE(launch.wait_until(
        [](const std::string& out) {
          const auto counts = numbers_between(out, "received ", " frames on ");
          return !counts.empty() && counts.back() >= 1;
        },
        20s))
        << launch.output();
    EXPECT_CONTAINS(launch.output(), "[launch] started iox-roudi (pid ");
    ::kill(launch.pid(), SIGINT);
    EXPECT_EQ(launch.wait_exit(10s), runtime::kExitOk) << launch.output();
    EXPECT_CONTAINS(launch.output(), "[launch] stopped iox-roudi");
    EXPECT_FALSE(transport::roudi_running()) << "the launcher stops the RouDi it started";
  }
  // Give the remaining tests their RouDi back.
  auto roudi = transport::RoudiProcess::ensure_running();
  ASSERT_TRUE(roudi.has_value()) << roudi.error().message();
  *roudi_ = std::move(roudi).value();
}

}  // namespace
}  // namespace tofpipe::testing
