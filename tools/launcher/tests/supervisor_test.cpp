// The supervisor with stand-in nodes (small shell scripts): line prefixing, restart policies,
// backoff and giving up, exit codes, and the stop sequence SIGTERM → SIGKILL after the grace
// period. No RouDi is involved; the multi-process tests with real nodes are in tests/.
#include "tofpipe/launcher/supervisor.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/runtime/shutdown.hpp"

namespace tofpipe::launcher {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    runtime::install_shutdown_handlers();
    runtime::reset_shutdown_request();
    dir_ = fs::temp_directory_path() /
           ("tofpipe_supervisor_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    runtime::reset_shutdown_request();
    fs::remove_all(dir_);
  }

  ResolvedNode node(const std::string& name, const std::string& script,
                    RestartPolicy restart = RestartPolicy::on_failure, int max_restarts = 5) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << "#!/bin/sh\n" << script << "\n";
    fs::permissions(path, fs::perms::owner_all);
    ResolvedNode n;
    n.spec.name = name;
    n.spec.type = name;
    n.spec.restart = restart;
    n.spec.max_restarts = max_restarts;
    n.executable = path.string();
    return n;
  }

  // Runs the supervisor with stdout and stderr captured into `output_`.
  int run(Supervisor& supervisor) {
    const fs::path capture = dir_ / "output.txt";
    const int fd = ::open(capture.c_str(), O_CREAT | O_TRUNC | O_WRONLY, 0600);
    const int saved_out = ::dup(STDOUT_FILENO);
    const int saved_err = ::dup(STDERR_FILENO);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    const int code = supervisor.run();
    ::dup2(saved_out, STDOUT_FILENO);
    ::dup2(saved_err, STDERR_FILENO);
    ::close(saved_out);
    ::close(saved_err);
    ::close(fd);
    std::ifstream in(capture);
    std::stringstream text;
    text << in.rdbuf();
    output_ = text.str();
    return code;
  }

  static SupervisorOptions fast() {
    SupervisorOptions o;
    o.backoff_initial = 50ms;
    o.backoff_max = 200ms;
    o.grace_period = 300ms;
    return o;
  }

  fs::path dir_;
  std::string output_;
};

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

TEST_F(SupervisorTest, PrefixesEveryLineOfStdoutAndStderrWithTheNodeName) {
  Supervisor s(
      {node("alpha", "echo hello; echo oops >&2; printf 'no newline'", RestartPolicy::never),
       node("beta", "echo one; echo two", RestartPolicy::never)},
      fast());
  EXPECT_EQ(run(s), runtime::kExitOk);
  EXPECT_CONTAINS(output_, "[alpha] hello\n");
  EXPECT_CONTAINS(output_, "[alpha] oops\n");
  EXPECT_CONTAINS(output_, "[alpha] no newline\n");
  // Lines of one node keep their order (other nodes' lines may come in between).
  const auto one = output_.find("[beta] one\n");
  const auto two = output_.find("[beta] two\n");
  ASSERT_NE(one, std::string::npos) << output_;
  ASSERT_NE(two, std::string::npos) << output_;
  EXPECT_LT(one, two);
  EXPECT_CONTAINS(output_, "[launch] started alpha");
}

TEST_F(SupervisorTest, ANodesNiceIsAddedToItsPriorityAndOthersKeepTheLaunchers) {
  // `nice` (coreutils) without arguments prints the niceness it runs at.
  errno = 0;
  const int own = ::getpriority(PRIO_PROCESS, 0);
  ResolvedNode writer = node("writer", "echo niceness=$(nice)", RestartPolicy::never);
  writer.spec.nice = 7;
  Supervisor s({writer, node("stage", "echo niceness=$(nice)", RestartPolicy::never)}, fast());
  EXPECT_EQ(run(s), runtime::kExitOk);
  EXPECT_CONTAINS(output_, "[writer] niceness=" + std::to_string(std::min(own + 7, 19)) + "\n");
  EXPECT_CONTAINS(output_, "[stage] niceness=" + std::to_string(own) + "\n");
}

TEST_F(SupervisorTest, AnIdleScheduledNodeRunsUnderSchedIdleAndOthersKeepTheNormalPolicy) {
  // `chrt -p PID` (util-linux) prints "pid N's current scheduling policy: SCHED_…".
  ResolvedNode writer = node("writer", "chrt -p $$", RestartPolicy::never);
  writer.spec.idle_scheduling = true;
  Supervisor s({writer, node("stage", "chrt -p $$", RestartPolicy::never)}, fast());
  EXPECT_EQ(run(s), runtime::kExitOk);
  EXPECT_CONTAINS(output_, "policy: SCHED_IDLE\n");
  EXPECT_CONTAINS(output_, "policy: SCHED_OTHER\n");
  // Each node's line carries its own tag.
  EXPECT_NE(output_.find("[writer] pid"), std::string::npos) << output_;
  const auto idle = output_.find("SCHED_IDLE");
  EXPECT_EQ(output_.rfind("[writer]", idle), output_.rfind("[", idle)) << output_;
}

TEST_F(SupervisorTest, RestartsACrashedNodeWithExponentialBackoffThenGivesUp) {
  // Each run aborts at once: 1 start + max_restarts (3) restarts, then the launcher gives up.
  Supervisor s({node("crasher", "kill -ABRT $$", RestartPolicy::on_failure, 3)}, fast());
  const auto start = Clock::now();
  EXPECT_EQ(run(s), runtime::kExitNodeFailed);
  const auto took = Clock::now() - start;
  ASSERT_EQ(s.outcomes().size(), 1u);
  EXPECT_EQ(s.outcomes()[0].starts, 4u);
  EXPECT_TRUE(s.outcomes()[0].gave_up);
  EXPECT_CONTAINS(s.outcomes()[0].last_exit, "killed by signal 6");
  // Backoff 50, 100, 200 ms (doubling, capped at 200 ms): at least 350 ms in all.
  EXPECT_GE(took, 350ms);
  EXPECT_CONTAINS(output_, "restarting in 50 ms");
  EXPECT_CONTAINS(output_, "restarting in 100 ms");
  EXPECT_CONTAINS(output_, "restarting in 200 ms");
  EXPECT_CONTAINS(output_, "giving up");
}

TEST_F(SupervisorTest, ALongRunResetsTheFailureStreak) {
  SupervisorOptions options = fast();
  options.rapid_failure = 100ms;  // runs of 150 ms are not rapid
  Supervisor s({node("flaky", "sleep 0.15; exit 1", RestartPolicy::on_failure, 1)}, options);
  std::thread stopper([] {
    std::this_thread::sleep_for(1200ms);
    runtime::request_shutdown();
  });
  const int code = run(s);
  stopper.join();
  EXPECT_EQ(code, runtime::kExitOk);  // stopped on request, never gave up
  EXPECT_FALSE(s.outcomes()[0].gave_up);
  EXPECT_GE(s.outcomes()[0].starts, 3u);
}

TEST_F(SupervisorTest, AConfigurationErrorIsNeverRestarted) {
  Supervisor s({node("bad_params", "echo 'demo.yaml:3: bad' >&2; exit 2", RestartPolicy::always),
                node("other", "exec sleep 30")},
               fast());
  EXPECT_EQ(run(s), runtime::kExitUsageError);
  EXPECT_EQ(s.outcomes()[0].starts, 1u);
  EXPECT_CONTAINS(output_, "[bad_params] demo.yaml:3: bad");
  EXPECT_CONTAINS(output_, "configuration error");
  EXPECT_CONTAINS(s.outcomes()[1].last_exit, "signal 15");  // the rest of the graph stopped
}

TEST_F(SupervisorTest, RestartNeverFailureStopsTheGraph) {
  Supervisor s(
      {node("once", "sleep 0.1; exit 1", RestartPolicy::never), node("other", "exec sleep 30")},
      fast());
  EXPECT_EQ(run(s), runtime::kExitNodeFailed);
  EXPECT_EQ(s.outcomes()[0].starts, 1u);
  EXPECT_EQ(s.outcomes()[0].last_exit, "exited with code 1");
}

TEST_F(SupervisorTest, CleanExitEndsAnOnFailureNodeAndAlwaysRestartsIt) {
  Supervisor done({node("job", "exit 0", RestartPolicy::on_failure)}, fast());
  EXPECT_EQ(run(done), runtime::kExitOk);
  EXPECT_EQ(done.outcomes()[0].starts, 1u);
  Supervisor again({node("job", "exit 0", RestartPolicy::always, 2)}, fast());
  EXPECT_EQ(run(again), runtime::kExitNodeFailed);  // 3 rapid exits in a row: gave up
  EXPECT_EQ(again.outcomes()[0].starts, 3u);
}

TEST_F(SupervisorTest, ShutdownSendsSigtermThenSigkillAfterTheGracePeriod) {
  // "stubborn" ignores SIGTERM and has a child of its own (same process group): both must go.
  const fs::path pid_file = dir_ / "grandchild.pid";
  Supervisor s({node("polite", "exec sleep 30"),
                node("stubborn", "trap '' TERM; sleep 30 & echo $! > " + pid_file.string() +
                                     "; while true; do sleep 0.05; done")},
               fast());
  // Ctrl-C once the stubborn node has installed its trap (it writes the pid file after it).
  Clock::time_point interrupted{};
  std::thread stopper([&] {
    for (int i = 0; i < 500 && !fs::exists(pid_file); ++i) std::this_thread::sleep_for(10ms);
    std::this_thread::sleep_for(50ms);
    interrupted = Clock::now();
    ::kill(::getpid(), SIGINT);  // what Ctrl-C does to the launcher
  });
  const int code = run(s);
  const auto stopped = Clock::now();
  stopper.join();
  const auto stop_took = stopped - interrupted;
  EXPECT_EQ(code, runtime::kExitOk);
  EXPECT_CONTAINS(s.outcomes()[0].last_exit, "signal 15");
  EXPECT_CONTAINS(s.outcomes()[1].last_exit, "signal 9");
  EXPECT_LT(stop_took, 10s);    // a hang cap, not a speed claim (ASan on a loaded CI)
  EXPECT_GE(stop_took, 300ms);  // SIGKILL only after the grace period
  EXPECT_CONTAINS(output_, "did not stop within 300 ms: SIGKILL");
  // The grandchild in the stubborn node's process group is gone too (no orphans).
  std::ifstream in(pid_file);
  pid_t grandchild = 0;
  in >> grandchild;
  ASSERT_GT(grandchild, 0);
  // Gone: no such process, or a zombie waiting for init to reap it (it is dead either way).
  auto dead = [](pid_t pid) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string pid_field, command, state;
    if (!(stat >> pid_field >> command >> state)) return true;
    return state == "Z" || state == "X";
  };
  bool gone = false;
  for (int i = 0; i < 50 && !gone; ++i) {
    gone = dead(grandchild);
    if (!gone) std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(gone) << "grandchild " << grandchild << " survived";
}

TEST_F(SupervisorTest, AnExecFailureIsANodeFailure) {
  ResolvedNode missing = node("missing", "true", RestartPolicy::never);
  missing.executable = (dir_ / "does_not_exist").string();
  Supervisor s({missing}, fast());
  EXPECT_EQ(run(s), runtime::kExitNodeFailed);
  EXPECT_EQ(s.outcomes()[0].last_exit, "exited with code 127");
}

TEST(NodeCommandLine, CarriesTheConfigAndTheCheckFlag) {
  ResolvedNode n;
  n.spec.name = "talker";
  n.spec.type = "test_talker";
  n.executable = "/x/tofpipe_node_test_talker";
  n.spec.params["rate_hz"] = runtime::RawParameter{"30", runtime::Origin{"a.yaml", 4}};
  const auto argv = node_command_line(n, true);
  ASSERT_EQ(argv.size(), 4u);
  EXPECT_EQ(argv[0], n.executable);
  EXPECT_EQ(argv[1], "--tofpipe-config");
  EXPECT_NE(argv[2].find("rate_hz"), std::string::npos);
  EXPECT_EQ(argv[3], "--check-params");
  EXPECT_EQ(node_command_line(n, false).size(), 3u);
}

}  // namespace
}  // namespace tofpipe::launcher
