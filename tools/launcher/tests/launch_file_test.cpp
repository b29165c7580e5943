#include "tofpipe/launcher/launch_file.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tofpipe/launcher/substitution.hpp"

namespace tofpipe::launcher {
namespace {
namespace fs = std::filesystem;
using runtime::ConfigError;

class LaunchFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tofpipe_launch_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
    return path.string();
  }
  // The error text of loading `path`, or "<no error>".
  static std::string error_of(const std::string& path, const ArgumentOverrides& args = {}) {
    try {
      load_launch_file(path, args);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "<no error>";
  }
  fs::path dir_;
};

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

TEST_F(LaunchFileTest, ParsesNodesParamsRemapsAndRestartPolicy) {
  const std::string path = write("demo.yaml", R"(# a talker and a listener
nodes:
  - name: talker
    type: test_talker
    params:
      rate_hz: 30
      width: 160
    remap: {moments: /demo/moments}
    restart: always
    max_restarts: 3
    nice: 10
    scheduling: idle
  - type: test_listener
    env: {TOFPIPE_LOG_LEVEL: debug}
)");
  const LaunchDescription d = load_launch_file(path, {});
  ASSERT_EQ(d.nodes.size(), 2u);
  const NodeSpec& talker = d.nodes[0];
  EXPECT_EQ(talker.name, "talker");
  EXPECT_EQ(talker.type, "test_talker");
  EXPECT_EQ(talker.origin.line, 3);
  EXPECT_EQ(talker.params.at("rate_hz").text, "30");
  EXPECT_EQ(talker.params.at("rate_hz").origin.line, 6);
  EXPECT_EQ(talker.params.at("width").origin.line, 7);
  EXPECT_EQ(talker.remap.at("moments"), "/demo/moments");
  EXPECT_EQ(talker.restart, RestartPolicy::always);
  EXPECT_EQ(talker.max_restarts, 3);
  EXPECT_EQ(talker.nice, 10);
  EXPECT_TRUE(talker.idle_scheduling);
  const NodeSpec& listener = d.nodes[1];
  EXPECT_EQ(listener.nice, 0);                // default: the launcher's own priority
  EXPECT_FALSE(listener.idle_scheduling);     // default: the normal policy
  EXPECT_EQ(listener.name, "test_listener");  // the name defaults to the type
  EXPECT_EQ(listener.restart, RestartPolicy::on_failure);
  EXPECT_EQ(listener.env.at("TOFPIPE_LOG_LEVEL"), "debug");
}

TEST_F(LaunchFileTest, MalformedYamlNamesFileLineAndColumn) {
  const std::string path = write("bad.yaml", "nodes:\n  - name: talker\n    type: [test_talker\n");
  const std::string e = error_of(path);
  EXPECT_CONTAINS(e, path + ":");
  EXPECT_CONTAINS(e, "malformed YAML");
  // yaml-cpp reports the unclosed flow sequence at the end of the input (line 4).
  EXPECT_TRUE(e.find(path + ":3:") != std::string::npos ||
              e.find(path + ":4:") != std::string::npos)
      << e;
}

TEST_F(LaunchFileTest, TabIndentationIsMalformedWithItsLine) {
  const std::string path = write("tabs.yaml", "nodes:\n  - name: a\n\t type: b\n");
  EXPECT_CONTAINS(error_of(path), "malformed YAML");
}

TEST_F(LaunchFileTest, UnknownFieldNamesLineAndAllowedFields) {
  const std::string path =
      write("typo.yaml", "nodes:\n  - name: talker\n    type: test_talker\n    parms: {a: 1}\n");
  const std::string e = error_of(path);
  EXPECT_CONTAINS(e, path + ":4:5: unknown field 'parms' in a node");
  EXPECT_CONTAINS(e, "params");
}

TEST_F(LaunchFileTest, BadFieldValuesNameTheField) {
  EXPECT_CONTAINS(error_of(write("r.yaml", "nodes:\n  - type: a\n    restart: sometimes\n")),
                  "r.yaml:3:14: node 'a': restart 'sometimes' must be never, on-failure or always");
  EXPECT_CONTAINS(error_of(write("m.yaml", "nodes:\n  - type: a\n    max_restarts: lots\n")),
                  "m.yaml:3:19: 'max_restarts' = 'lots' must be an integer");
  EXPECT_CONTAINS(error_of(write("p.yaml", "nodes:\n  - type: a\n    nice: 25\n")),
                  "p.yaml:3:11: 'nice' = '25'");
  EXPECT_CONTAINS(error_of(write("s.yaml", "nodes:\n  - type: a\n    scheduling: lazy\n")),
                  "s.yaml:3:17: 'scheduling' = 'lazy' must be normal or idle");
  EXPECT_CONTAINS(error_of(write("t.yaml", "nodes:\n  - name: a\n")),
                  "t.yaml:2:5: node has no 'type'");
  EXPECT_CONTAINS(error_of(write("n.yaml", "nodes:\n  - type: a\n    name: my-node\n")),
                  "n.yaml:3:11: node name 'my-node' must be");
  EXPECT_CONTAINS(error_of(write("p.yaml", "nodes:\n  - type: a\n    params: {x: {y: 1}}\n")),
                  "p.yaml:3:17: node 'a': parameter 'x' must be a scalar or a list of scalars");
  EXPECT_CONTAINS(error_of(write("l.yaml", "nodes:\n  - type: a\n    params: {x: [1, [2]]}\n")),
                  "l.yaml:3:21: node 'a': parameter 'x': list elements must be scalars");
  EXPECT_CONTAINS(
      error_of(write("remap.yaml", "nodes:\n  - type: a\n    remap: {m: 'bad topic'}\n")),
      "not a valid topic name");
  EXPECT_CONTAINS(error_of(write("top.yaml", "node:\n  - type: a\n")),
                  "top.yaml:1:1: unknown field 'node' in a launch file");
  EXPECT_CONTAINS(error_of(write("empty.yaml", "")), "launch file is empty");
  EXPECT_CONTAINS(error_of(write("none.yaml", "nodes: []\n")), "starts no nodes");
  EXPECT_CONTAINS(error_of((dir_ / "missing.yaml").string()), "does not exist");
}

TEST_F(LaunchFileTest, DuplicateNodeNamesNameBothLocations) {
  const std::string path = write("dup.yaml", "nodes:\n  - type: a\n  - type: a\n");
  const std::string e = error_of(path);
  EXPECT_CONTAINS(e, path + ":3: duplicate node name 'a' (first defined at " + path + ":2)");
}

TEST_F(LaunchFileTest, ArgumentsDefaultsOverridesAndEnv) {
  ::setenv("TOFPIPE_TEST_CAMERA", "cam7", 1);
  ::unsetenv("TOFPIPE_TEST_UNSET");
  const std::string path = write("args.yaml", R"(args:
  rate_hz: 30
  topic: {default: /demo/moments, description: where}
  camera: {default: $(env TOFPIPE_TEST_CAMERA)}
  prefix: $(env TOFPIPE_TEST_UNSET /fallback)
nodes:
  - name: talker
    type: test_talker
    params: {rate_hz: $(arg rate_hz), label: "$(arg camera)-x", dir: $(dirname),
             frequencies_hz: [20e6, $(arg rate_hz)]}
    remap: {moments: $(arg prefix)$(arg topic)}
)");
  LaunchDescription d = load_launch_file(path, {});
  EXPECT_EQ(d.nodes[0].params.at("rate_hz").text, "30");
  EXPECT_EQ(d.nodes[0].params.at("label").text, "cam7-x");
  EXPECT_EQ(d.nodes[0].params.at("dir").text, fs::canonical(dir_).string());
  EXPECT_EQ(d.nodes[0].params.at("frequencies_hz").text, "[20e6, 30]");
  EXPECT_EQ(d.nodes[0].remap.at("moments"), "/fallback/demo/moments");
  d = load_launch_file(path, parse_argument_overrides({"rate_hz:=60", "topic:=/x"}));
  EXPECT_EQ(d.nodes[0].params.at("rate_hz").text, "60");
  EXPECT_EQ(d.nodes[0].remap.at("moments"), "/fallback/x");
  EXPECT_EQ(d.args.at("rate_hz"), "60");
}

TEST_F(LaunchFileTest, ArgumentErrors) {
  const std::string path = write("a.yaml", "args:\n  need: {}\nnodes:\n  - type: $(arg need)\n");
  EXPECT_CONTAINS(error_of(path),
                  "a.yaml:2:3: launch argument 'need' has no default and was not given");
  EXPECT_EQ(error_of(path, {{"need", "x"}}), "<no error>");
  EXPECT_CONTAINS(error_of(path, {{"need", "x"}, {"other", "y"}}),
                  "launch argument 'other' (given on the command line) is not declared");
  const std::string undeclared = write("u.yaml", "nodes:\n  - type: $(arg nope)\n");
  EXPECT_CONTAINS(error_of(undeclared), "u.yaml:2: unknown launch argument 'nope'");
  const std::string bad_sub = write("s.yaml", "nodes:\n  - type: $(find x)\n");
  EXPECT_CONTAINS(error_of(bad_sub), "s.yaml:2: unknown substitution '$(find x)'");
  const std::string open = write("o.yaml", "nodes:\n  - type: $(arg x\n");
  EXPECT_CONTAINS(error_of(open), "o.yaml:2: unterminated substitution");
  ::unsetenv("TOFPIPE_TEST_UNSET");
  const std::string env = write("e.yaml", "nodes:\n  - type: $(env TOFPIPE_TEST_UNSET)\n");
  EXPECT_CONTAINS(error_of(env), "environment variable 'TOFPIPE_TEST_UNSET' is not set");
  EXPECT_THROW(parse_argument_overrides({"rate_hz=3"}), ConfigError);
}

TEST_F(LaunchFileTest, IncludesPassArgumentsAndInheritTheIncludersValues) {
  write("sub/camera.yaml", R"(args:
  camera: cam0
  rate_hz: 10
nodes:
  - name: $(arg camera)_talker
    type: test_talker
    params: {rate_hz: $(arg rate_hz)}
    remap: {moments: /$(arg camera)/moments}
)");
  const std::string top = write("top.yaml", R"(args:
  rate_hz: 25
include:
  - file: sub/camera.yaml
    args: {camera: left}
  - {file: sub/camera.yaml, args: {camera: right, rate_hz: 5}}
nodes:
  - type: test_listener
)");
  const LaunchDescription d = load_launch_file(top, {{"rate_hz", "40"}});
  ASSERT_EQ(d.nodes.size(), 3u);
  EXPECT_EQ(d.nodes[0].name, "left_talker");
  EXPECT_EQ(d.nodes[0].params.at("rate_hz").text, "40");  // inherited from the includer
  EXPECT_EQ(d.nodes[0].remap.at("moments"), "/left/moments");
  EXPECT_EQ(d.nodes[1].name, "right_talker");
  EXPECT_EQ(d.nodes[1].params.at("rate_hz").text, "5");  // passed explicitly
  EXPECT_EQ(d.nodes[2].name, "test_listener");
  EXPECT_CONTAINS(d.nodes[0].origin.to_string(), "camera.yaml:5");
}

TEST_F(LaunchFileTest, IncludeErrorsNameTheIncludedFileOrTheIncludeLine) {
  write("inner.yaml", "nodes:\n  - type: a\n    bogus: 1\n");
  const std::string top =
      write("top.yaml", "include:\n  - file: inner.yaml\n  - file: gone.yaml\n");
  EXPECT_CONTAINS(error_of(top), "inner.yaml:3:5: unknown field 'bogus'");
  write("inner.yaml", "nodes:\n  - type: a\n");
  EXPECT_CONTAINS(error_of(top), "top.yaml:3:11: launch file");
  EXPECT_CONTAINS(error_of(top), "gone.yaml' does not exist");
  const std::string self = write("self.yaml", "include: [self.yaml]\nnodes:\n  - type: a\n");
  EXPECT_CONTAINS(error_of(self), "include cycle");
  write("args_inner.yaml", "nodes:\n  - type: a\n");
  const std::string undeclared =
      write("pass.yaml", "include:\n  - {file: args_inner.yaml, args: {x: 1}}\n");
  EXPECT_CONTAINS(error_of(undeclared),
                  "launch argument 'x' (given by the include) is not declared");
}

TEST(Substitution, ReplacesEveryOccurrence) {
  std::map<std::string, std::string, std::less<>> args{{"a", "1"}, {"b", "two"}};
  SubstitutionContext context{&args, "/d"};
  EXPECT_EQ(substitute("x$(arg a)y$(arg b)z$(arg a)", context, {}), "x1ytwoz1");
  EXPECT_EQ(substitute("$(dirname)/f.yaml", context, {}), "/d/f.yaml");
  EXPECT_EQ(substitute("no substitution $ ( )", context, {}), "no substitution $ ( )");
}

}  // namespace
}  // namespace tofpipe::launcher
