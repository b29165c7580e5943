// `tofpipe launch` refuses bad input before it starts anything, with an error naming the file
// and line or field: malformed YAML, unknown node types, bad and unknown parameters, bad
// command-line arguments. None of this needs RouDi. Also: every subcommand's --help, and
// `tofpipe doctor`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "process_helpers.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/transport/roudi.hpp"

namespace tofpipe::testing {
namespace {
namespace fs = std::filesystem;

class LaunchErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tofpipe_launch_errors_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  fs::path dir_;
};

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

TEST_F(LaunchErrors, MalformedYamlNamesFileAndLine) {
  const std::string path = write("bad.yaml",
                                 "nodes:\n"
                                 "  - name: talker\n"
                                 "    type: test_talker\n"
                                 "    params: {rate_hz: 30\n"
                                 "  - name: listener\n");
  const auto run = run_tofpipe({"launch", path});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output, path + ":");
  EXPECT_CONTAINS(run.output, "malformed YAML");
  EXPECT_EQ(run.output.find("started"), std::string::npos) << "nothing may start";
}

TEST_F(LaunchErrors, UnknownNodeTypeNamesFileLineNodeAndKnownTypes) {
  const std::string path = write("unknown.yaml",
                                 "nodes:\n"
                                 "  - name: talker\n"
                                 "    type: test_talker\n"
                                 "  - name: ghost\n"
                                 "    type: no_such_node\n");
  const auto run = run_tofpipe({"launch", path});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output, path + ":4: node 'ghost': unknown node type 'no_such_node'");
  EXPECT_CONTAINS(run.output, "no executable tofpipe_node_no_such_node");
  EXPECT_CONTAINS(run.output, "test_listener, test_talker");
}

TEST_F(LaunchErrors, OutOfRangeParameterNamesFileLineNodeParameterAndValue) {
  const std::string path = write("param.yaml",
                                 "nodes:\n"
                                 "  - name: talker\n"
                                 "    type: test_talker\n"
                                 "    params:\n"
                                 "      width: 160\n"
                                 "      rate_hz: 5000\n");
  const auto start = std::chrono::steady_clock::now();
  const auto run = run_tofpipe({"launch", path});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output, path +
                                  ":6: node 'talker': parameter 'rate_hz' = '5000' is out of "
                                  "range [0.1, 1000] Hz");
  EXPECT_EQ(run.output.find("iox-roudi"), std::string::npos) << "checked before RouDi";
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST_F(LaunchErrors, UnknownAndMistypedParametersAreErrors) {
  const std::string path = write("typo.yaml",
                                 "nodes:\n"
                                 "  - name: listener\n"
                                 "    type: test_listener\n"
                                 "    params:\n"
                                 "      queue_capacty: 4\n"
                                 "  - name: talker\n"
                                 "    type: test_talker\n"
                                 "    params: {width: wide}\n");
  const auto run = run_tofpipe({"launch", path});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  // Both nodes' errors are reported in one go.
  EXPECT_CONTAINS(run.output, path + ":5: node 'listener': unknown parameter 'queue_capacty'");
  EXPECT_CONTAINS(run.output, "this node declares: queue_capacity, exit_after_frames");
  EXPECT_CONTAINS(run.output,
                  path + ":8: node 'talker': parameter 'width' = 'wide' is not an integer");
}

TEST_F(LaunchErrors, ArgumentSubstitutionReachesTheNodesParameters) {
  // demo.yaml's rate_hz argument flows through the include into the talker's parameter.
  const auto run = run_tofpipe({"launch", source_path("launch/demo.yaml"), "rate_hz:=0"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output,
                  "include/talker.yaml:17: node 'talker': parameter 'rate_hz' = '0' "
                  "is out of range");
  const auto ok = run_tofpipe({"launch", source_path("launch/demo.yaml"), "--check", "--print",
                               "rate_hz:=60", "topic:=/other/moments"});
  EXPECT_EQ(ok.exit_code, runtime::kExitOk) << ok.output;
  EXPECT_CONTAINS(ok.output, "param rate_hz = 60");
  EXPECT_CONTAINS(ok.output, "remap moments -> /other/moments");
}

TEST_F(LaunchErrors, BadCommandLineArgumentsAreUsageErrors) {
  const std::string demo = source_path("launch/demo.yaml");
  auto run = run_tofpipe({"launch", demo, "rate_hz=3"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output, "'rate_hz=3' is not a launch argument (write name:=value)");
  run = run_tofpipe({"launch", demo, "--check", "speed:=3"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output,
                  "launch argument 'speed' (given on the command line) is not declared");
  run = run_tofpipe({"launch", (dir_ / "missing.yaml").string()});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  EXPECT_CONTAINS(run.output, "does not exist");
  run = run_tofpipe({"launch"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  run = run_tofpipe({"launch", demo, "--grace-ms", "5"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  run = run_tofpipe({"no-such-command"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  run = run_tofpipe({"topic", "hz"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
  run = run_tofpipe({"topic", "hz", "not a topic"});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError);
}

TEST_F(LaunchErrors, EveryCheckedInLaunchFileValidates) {
  // Structure, node types and every node's parameters (tofpipe launch --check), no RouDi.
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(source_path("launch"))) {
    if (entry.path().extension() != ".yaml") continue;
    const auto run = run_tofpipe({"launch", entry.path().string(), "--check"});
    EXPECT_EQ(run.exit_code, runtime::kExitOk) << entry.path() << ":\n" << run.output;
    ++checked;
  }
  EXPECT_GE(checked, 2);  // demo.yaml, two_talkers.yaml at least
}

TEST_F(LaunchErrors, WithoutRoudiCommandsAndNodesFailFastWithExitCode3) {
  if (transport::roudi_running()) GTEST_SKIP() << "a RouDi is running on this host";
  using namespace std::chrono_literals;
  const std::vector<std::vector<std::string>> commands{
      {tofpipe_binary(), "topic", "list"},
      {tofpipe_binary(), "topic", "hz", "/demo/moments", "-d", "1"},
      {tofpipe_binary(), "topic", "echo", "/demo/moments", "-n", "1"},
      {tofpipe_binary(), "node", "list"},
      {std::string(TOFPIPE_BINARY_DIR) + "/bin/tofpipe_node_test_talker"},
      {std::string(TOFPIPE_BINARY_DIR) + "/bin/tofpipe_node_test_listener"}};
  for (const auto& argv : commands) {
    // iceoryx alone would wait 60 s for RouDi and abort. Our wait is InitOptions::roudi_wait
    // (1.5 s), which the message states; the 20 s cap only catches a hang (process start under
    // ASan on a loaded 2-core CI adds seconds, so wall time is not asserted).
    const auto run = launcher::run_and_capture(argv, {}, 20s);
    // Another test run on this host may start a RouDi meanwhile: then this check cannot run.
    if (transport::roudi_running()) GTEST_SKIP() << "a RouDi started while the test ran";
    EXPECT_EQ(run.exit_code, runtime::kExitUnavailable) << argv[0] << " " << run.output;
    EXPECT_CONTAINS(run.output, "iox-roudi is not running");
    EXPECT_CONTAINS(run.output, "within 1500 ms");
  }
}

TEST_F(LaunchErrors, EverySubcommandHasHelp) {
  for (const auto& args : std::vector<std::vector<std::string>>{{"--help"},
                                                                {"launch", "--help"},
                                                                {"topic", "--help"},
                                                                {"topic", "list", "--help"},
                                                                {"topic", "hz", "--help"},
                                                                {"topic", "echo", "--help"},
                                                                {"node", "--help"},
                                                                {"node", "list", "--help"},
                                                                {"doctor", "--help"}}) {
    const auto run = run_tofpipe(args);
    EXPECT_EQ(run.exit_code, runtime::kExitOk) << args.front() << ": " << run.output;
    EXPECT_CONTAINS(run.output, "Usage:");
  }
}

TEST_F(LaunchErrors, DoctorReportsEveryCheck) {
  const auto run = run_tofpipe({"doctor"});
  // 0 when nothing required is missing, 3 otherwise; either way each check is reported.
  EXPECT_TRUE(run.exit_code == runtime::kExitOk || run.exit_code == runtime::kExitUnavailable)
      << run.output;
  EXPECT_CONTAINS(run.output, "iox-roudi");
  EXPECT_CONTAINS(run.output, "RouDi config");
  EXPECT_CONTAINS(run.output, "/dev/shm size");
  // Every node this build has is listed (sorted, comma-separated), wherever it sits in the list.
  EXPECT_CONTAINS(run.output, "node types: ");
  for (const char* type : {"calibration", "range", "sim", "test_listener", "test_talker"})
    EXPECT_CONTAINS(run.output, type);
  EXPECT_CONTAINS(run.output, "USB");
  EXPECT_CONTAINS(run.output, "failure(s)");
  // A host without a USB bus is reported, not a failure.
  const auto no_usb = run_tofpipe({"doctor", "--usb-root", (dir_ / "no_usb").string()});
  EXPECT_CONTAINS(no_usb.output, "[info] no USB bus");
  // A RouDi config that does not exist is a failure: exit 3.
  const auto bad = run_tofpipe({"doctor", "--roudi-config", (dir_ / "none.toml").string()});
  EXPECT_EQ(bad.exit_code, runtime::kExitUnavailable) << bad.output;
  EXPECT_CONTAINS(bad.output, "[FAIL] RouDi config");
}

}  // namespace
}  // namespace tofpipe::testing
