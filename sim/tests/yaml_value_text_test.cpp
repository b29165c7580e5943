// quote_value / describe_yaml_value (yaml_value_text.hpp): the "(value: …)" text of the scene
// and bench suite loaders' error messages.
#include "tofpipe/sim/yaml_value_text.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>

namespace tofpipe::sim {
namespace {

TEST(YamlValueText, QuotesAndSanitises) {
  EXPECT_EQ(quote_value("steel"), "\"steel\"");
  EXPECT_EQ(quote_value(""), "\"\"");
  // Control bytes (a terminal escape, a newline, DEL) become '?'; other bytes (UTF-8) stay.
  EXPECT_EQ(quote_value("a\x1b[2Jb\nc\x7f"), "\"a?[2Jb?c?\"");
  EXPECT_EQ(quote_value("µm"), "\"µm\"");
  // At most 80 bytes are shown.
  EXPECT_EQ(quote_value(std::string(80, 'y')), "\"" + std::string(80, 'y') + "\"");
  EXPECT_EQ(quote_value(std::string(81, 'y')), "\"" + std::string(80, 'y') + "...\"");
}

TEST(YamlValueText, DescribesEveryNodeType) {
  YAML::Node doc = YAML::Load("{a: music, b: [1, 2], c: {d: 1}, e: ~, f: '9'}");
  EXPECT_EQ(describe_yaml_value(doc["a"]), "\"music\"");
  EXPECT_EQ(describe_yaml_value(doc["b"]), "a list");
  EXPECT_EQ(describe_yaml_value(doc["c"]), "a mapping");
  EXPECT_EQ(describe_yaml_value(doc["e"]), "empty");
  EXPECT_EQ(describe_yaml_value(doc["f"]), "\"9\"");  // the text as written, quotes stripped
  // A key looked up for writing but never assigned (a const lookup would throw instead).
  EXPECT_EQ(describe_yaml_value(doc["missing"]), "undefined");
}

}  // namespace
}  // namespace tofpipe::sim
