#include "tofpipe/runtime/node_options.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tofpipe/runtime/topic_names.hpp"

namespace tofpipe::runtime {
namespace {

NodeOptions parse(std::vector<std::string> args) {
  std::vector<const char*> argv{"tofpipe_node_x"};
  for (const auto& a : args) argv.push_back(a.c_str());
  return parse_node_arguments("test_talker", static_cast<int>(argv.size()), argv.data());
}

TEST(NodeOptions, DefaultsToTheTypeAsName) {
  const NodeOptions o = parse({});
  EXPECT_EQ(o.name, "test_talker");
  EXPECT_EQ(o.type, "test_talker");
  EXPECT_TRUE(o.params.empty());
  EXPECT_DOUBLE_EQ(o.status_period_s, 1.0);
}

TEST(NodeOptions, RosStyleCommandLine) {
  const NodeOptions o =
      parse({"--name", "cam0_talker", "-p", "rate_hz:=60", "--remap", "moments:=/cam0/moments",
             "--log-level", "debug", "--check-params", "--status-period", "0.5"});
  EXPECT_EQ(o.name, "cam0_talker");
  ASSERT_EQ(o.params.count("rate_hz"), 1u);
  EXPECT_EQ(o.params.at("rate_hz").text, "60");
  EXPECT_EQ(o.params.at("rate_hz").origin.to_string(), "<command line>");
  EXPECT_EQ(o.remap.at("moments"), "/cam0/moments");
  EXPECT_EQ(o.log_level, "debug");
  EXPECT_TRUE(o.check_only);
  EXPECT_DOUBLE_EQ(o.status_period_s, 0.5);
}

TEST(NodeOptions, BadArgumentsAreConfigErrors) {
  EXPECT_THROW(parse({"--bogus"}), ConfigError);
  EXPECT_THROW(parse({"-p", "rate_hz=60"}), ConfigError);
  EXPECT_THROW(parse({"-p"}), ConfigError);
  EXPECT_THROW(parse({"--status-period", "0"}), ConfigError);
  EXPECT_THROW(parse({"--tofpipe-config", "{unclosed"}), ConfigError);
}

TEST(NodeOptions, LauncherEncodingRoundTripsWithLinesAndExactText) {
  NodeOptions in;
  in.name = "talker";
  in.type = "test_talker";
  in.origin = Origin{"launch/demo.yaml", 12};
  in.params["rate_hz"] = RawParameter{"30", Origin{"launch/demo.yaml", 15}};
  in.params["label"] = RawParameter{"007: yes, \"quoted\"", Origin{"launch/demo.yaml", 16}};
  in.params["flag"] = RawParameter{"true", Origin{"launch/demo.yaml", 17}};
  in.remap["moments"] = "/cam0/moments";
  const std::string encoded = encode_node_config(in);
  const NodeOptions out = parse({"--tofpipe-config", encoded});
  EXPECT_EQ(out.name, "talker");
  EXPECT_EQ(out.type, "test_talker");
  EXPECT_EQ(out.origin.to_string(), "launch/demo.yaml:12");
  EXPECT_EQ(out.params.at("rate_hz").text, "30");
  EXPECT_EQ(out.params.at("rate_hz").origin.to_string(), "launch/demo.yaml:15");
  EXPECT_EQ(out.params.at("label").text, "007: yes, \"quoted\"");
  EXPECT_EQ(out.params.at("flag").text, "true");
  EXPECT_EQ(out.remap.at("moments"), "/cam0/moments");
}

TEST(TopicRemap, ResolvesDeclaredNames) {
  TopicRemap remap(std::map<std::string, std::string, std::less<>>{{"moments", "/cam0/moments"},
                                                                   {"/abs", "/other"}});
  EXPECT_EQ(remap.resolve("moments"), "/cam0/moments");
  EXPECT_EQ(remap.resolve("range"), "/range");
  EXPECT_EQ(remap.resolve("/abs"), "/other");
  EXPECT_EQ(remap.resolve("/x/y"), "/x/y");
}

TEST(TopicRemap, InvalidTargetNamesTheOrigin) {
  try {
    TopicRemap remap(std::map<std::string, std::string, std::less<>>{{"moments", "/cam 0"}},
                     Origin{"launch/a.yaml", 3});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("launch/a.yaml:3: remap target of 'moments' '/cam 0'"),
              std::string::npos)
        << e.what();
  }
  using Rules = std::map<std::string, std::string, std::less<>>;
  EXPECT_THROW(TopicRemap(Rules{{"a", "/x//y"}}), ConfigError);
  EXPECT_THROW(TopicRemap(Rules{{"a", "/x/"}}), ConfigError);
  EXPECT_THROW(TopicRemap(Rules{{"a", std::string(101, 'a')}}), ConfigError);
}

}  // namespace
}  // namespace tofpipe::runtime
