#include "tofpipe/runtime/parameters.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace tofpipe::runtime {
namespace {

ParameterSet make(std::map<std::string, std::string> given) {
  std::map<std::string, RawParameter, std::less<>> values;
  int line = 10;
  for (const auto& [k, v] : given) values[k] = RawParameter{v, Origin{"launch/demo.yaml", line++}};
  return ParameterSet("talker", Origin{"launch/demo.yaml", 7}, std::move(values));
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(Parameters, DefaultsApplyWhenNotGiven) {
  ParameterSet p = make({});
  EXPECT_DOUBLE_EQ(p.declare<double>("rate_hz", 30.0, "Hz", 0.1, 1000.0, "rate"), 30.0);
  EXPECT_EQ(p.declare<int>("width", 160, "px", 1, 640, "width"), 160);
  EXPECT_TRUE(p.declare_bool("verbose", true, "v"));
  EXPECT_EQ(p.declare_string("mode", "fast", "m", {"fast", "slow"}), "fast");
  EXPECT_NO_THROW(p.seal());
  ASSERT_EQ(p.declarations().size(), 4u);
  EXPECT_EQ(p.declarations()[0].unit, "Hz");
  EXPECT_FALSE(p.declarations()[0].from_launch_file);
}

TEST(Parameters, GivenValuesAreParsedByType) {
  ParameterSet p = make({{"rate_hz", "12.5"},
                         {"width", "+320"},
                         {"verbose", "false"},
                         {"mode", "slow"},
                         {"count", "-3"}});
  EXPECT_DOUBLE_EQ(p.declare<double>("rate_hz", 30.0, "Hz", 0.1, 1000.0, "rate"), 12.5);
  EXPECT_EQ(p.declare<std::uint32_t>("width", 160, "px", 1, 640, "width"), 320u);
  EXPECT_FALSE(p.declare_bool("verbose", true, "v"));
  EXPECT_EQ(p.declare_string("mode", "fast", "m", {"fast", "slow"}), "slow");
  EXPECT_EQ(p.declare<std::int64_t>("count", 0, "", -10, 10, "c"), -3);
  EXPECT_NO_THROW(p.seal());
  EXPECT_TRUE(p.declarations()[0].from_launch_file);
}

TEST(Parameters, OutOfRangeNamesFileLineNodeParameterValueAndRange) {
  ParameterSet p = make({{"rate_hz", "5000"}});
  const std::string e =
      error_of([&] { p.declare<double>("rate_hz", 30.0, "Hz", 0.1, 1000.0, "rate"); });
  EXPECT_EQ(e,
            "launch/demo.yaml:10: node 'talker': parameter 'rate_hz' = '5000' is out of "
            "range [0.1, 1000] Hz");
}

TEST(Parameters, WrongTypesAreErrors) {
  EXPECT_NE(error_of([] {
              make({{"w", "12px"}}).declare<int>("w", 1, "px", 0, 100, "");
            }).find("parameter 'w' = '12px' is not an integer"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"w", "1.5"}}).declare<int>("w", 1, "px", 0, 100, "");
            }).find("is not an integer"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"r", "nan"}}).declare<double>("r", 1, "", 0, 100, "");
            }).find("is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"r", "inf"}}).declare<double>("r", 1, "", 0, 1e300, "");
            }).find("is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"b", "yes"}}).declare_bool("b", false, "");
            }).find("is not a boolean"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"m", "medium"}}).declare_string("m", "a", "", {"a", "b"});
            }).find("is not one of: a, b"),
            std::string::npos);
}

TEST(Parameters, UnknownParameterIsAnErrorAtSealListingDeclaredOnes) {
  ParameterSet p = make({{"rate_hz", "10"}, {"rat_hz", "10"}});
  p.declare<double>("rate_hz", 30.0, "Hz", 0.1, 1000.0, "rate");
  const std::string e = error_of([&] { p.seal(); });
  EXPECT_EQ(e,
            "launch/demo.yaml:10: node 'talker': unknown parameter 'rat_hz' = '10' (this node "
            "declares: rate_hz)");
}

TEST(Parameters, DeclaringAfterSealOrTwiceIsAProgrammingError) {
  ParameterSet p = make({});
  p.declare<int>("a", 1, "", 0, 2, "");
  EXPECT_THROW(p.declare<int>("a", 1, "", 0, 2, ""), std::logic_error);
  p.seal();
  EXPECT_THROW(p.declare<int>("b", 1, "", 0, 2, ""), std::logic_error);
}

TEST(Parameters, ListsOfNumbers) {
  ParameterSet p = make({{"frequencies_hz", "[20e6, 40e6 ,60e6]"}, {"ids", "3"}});
  EXPECT_EQ(p.declare_list<double>("frequencies_hz", {20e6}, "Hz", 1e3, 1e9, "f"),
            (std::vector<double>{20e6, 40e6, 60e6}));
  EXPECT_EQ(p.declare_list<int>("ids", {0, 1}, "", 0, 3, "ids"), (std::vector<int>{3}));
  EXPECT_EQ(p.declare_list<int>("unset", {0, 1}, "", 0, 3, "ids"), (std::vector<int>{0, 1}));
  EXPECT_NO_THROW(p.seal());
  EXPECT_EQ(error_of([] {
              make({{"f", "[1e6, x]"}}).declare_list<double>("f", {1.0}, "Hz", 0, 1e9, "");
            }),
            "launch/demo.yaml:10: node 'talker': parameter 'f' = '[1e6, x]' element 2 'x' is not "
            "a finite number");
  EXPECT_NE(error_of([] {
              make({{"f", "[1, 2e9]"}}).declare_list<double>("f", {1.0}, "Hz", 0, 1e9, "");
            }).find("element 2 '2e9' is out of range [0, 1000000000] Hz"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"f", "[1.5]"}}).declare_list<int>("f", {1}, "", 0, 9, "");
            }).find("element 1 '1.5' is not an integer"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"f", "[]"}}).declare_list<int>("f", {1}, "", 0, 9, "", 1, 4);
            }).find("has 0 elements; it needs 1..4"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              make({{"f", "[1,2,3]"}}).declare_list<int>("f", {1}, "", 0, 9, "", 1, 2);
            }).find("has 3 elements; it needs 1..2"),
            std::string::npos);
}

TEST(Parameters, CommandLineOriginReadsAsCommandLine) {
  std::map<std::string, RawParameter, std::less<>> values{{"x", RawParameter{"7", Origin{}}}};
  ParameterSet p("n", Origin{}, values);
  EXPECT_EQ(error_of([&] { p.declare<int>("x", 1, "", 0, 5, ""); }),
            "<command line>: node 'n': parameter 'x' = '7' is out of range [0, 5]");
}

}  // namespace
}  // namespace tofpipe::runtime
