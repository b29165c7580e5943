// Suite file loader: a valid suite loads; every bad file is rejected with a message naming the
// file, the field and the value (bench/suite/include/tofpipe/bench/suite.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tofpipe/bench/suite.hpp"

namespace {

using tofpipe::bench::load_suite;
using tofpipe::bench::SuiteError;

std::string write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("bench_suite_loader_" + std::to_string(::getpid()) + "_" + name + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

const std::string kValid = R"(name: tiny
frequencies:
  - {m: [3, 4], hz: [23.0e6]}
scenes:
  - {name: fig11a_sparse, path: sim/scenes/fig11a_sparse.yaml, kind: sparse, takes: 2}
runs:
  - {scenes: [fig11a_sparse], methods: [naive, mese], m: [3, 4], snr: [scene, 30]}
maps:
  - {scene: fig11a_sparse, m: 4}
)";

// The message of the SuiteError `text` raises (empty if it loads).
std::string error_of(const std::string& name, const std::string& text) {
  const std::string path = write(name, text);
  try {
    load_suite(path, TOFPIPE_SOURCE_DIR);
  } catch (const SuiteError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;  // names the file
    return message;
  }
  return "";
}

void replace(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

TEST(SuiteLoader, ValidSuiteLoads) {
  const auto suite = load_suite(write("valid", kValid), TOFPIPE_SOURCE_DIR);
  EXPECT_EQ(suite.name, "tiny");
  ASSERT_EQ(suite.scenes.size(), 1u);
  EXPECT_EQ(suite.scenes[0].takes, 2u);
  ASSERT_EQ(suite.runs.size(), 1u);
  EXPECT_EQ(suite.runs[0].methods.size(), 2u);
  ASSERT_EQ(suite.runs[0].snr.size(), 2u);
  EXPECT_FALSE(suite.runs[0].snr[0].has_value());
  EXPECT_DOUBLE_EQ(*suite.runs[0].snr[1], 30.0);
  EXPECT_EQ(suite.base_frequencies(suite.runs[0], 4), std::vector<double>{23e6});
  EXPECT_TRUE(std::filesystem::path(suite.scenes[0].path).is_absolute());
}

TEST(SuiteLoader, UnknownKeyNamesFieldAndKnownKeys) {
  std::string text = kValid;
  replace(text, "takes: 2", "take: 2");
  const std::string e = error_of("unknown_key", text);
  EXPECT_NE(e.find("scenes[0].take"), std::string::npos) << e;
  EXPECT_NE(e.find("takes"), std::string::npos) << e;
}

TEST(SuiteLoader, UnknownMethodNamesValue) {
  std::string text = kValid;
  replace(text, "methods: [naive, mese]", "methods: [naive, music]");
  const std::string e = error_of("method", text);
  EXPECT_NE(e.find("runs[0].methods[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("\"music\""), std::string::npos) << e;
}

// Values are shown as the scene loader shows them (sim/yaml_value_text.hpp): double-quoted, a
// long one cut after 80 bytes.
TEST(SuiteLoader, LongValueIsCutInTheMessage) {
  std::string text = kValid;
  const std::string name(200, 'x');
  replace(text, "methods: [naive, mese]", "methods: [naive, " + name + "]");
  const std::string e = error_of("long_method", text);
  EXPECT_NE(e.find("(value: \"" + std::string(80, 'x') + "...\")"), std::string::npos) << e;
  EXPECT_EQ(e.find(name), std::string::npos) << e;
}

TEST(SuiteLoader, OrderOutOfRange) {
  std::string text = kValid;
  replace(text, "m: [3, 4], snr", "m: [3, 9], snr");
  const std::string e = error_of("order", text);
  EXPECT_NE(e.find("runs[0].m[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("\"9\""), std::string::npos) << e;
}

TEST(SuiteLoader, MissingFrequencyForOrder) {
  std::string text = kValid;
  replace(text, "m: [3, 4], hz", "m: [3], hz");
  const std::string e = error_of("frequency", text);
  EXPECT_NE(e.find("runs[0].m"), std::string::npos) << e;
  EXPECT_NE(e.find("m = 4"), std::string::npos) << e;
}

TEST(SuiteLoader, BadSnrAndKindAndPath) {
  std::string snr = kValid;
  replace(snr, "snr: [scene, 30]", "snr: [scene, loud]");
  std::string e = error_of("snr", snr);
  EXPECT_NE(e.find("runs[0].snr[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("\"loud\""), std::string::npos) << e;

  std::string kind = kValid;
  replace(kind, "kind: sparse", "kind: foggy");
  e = error_of("kind", kind);
  EXPECT_NE(e.find("scenes[0].kind"), std::string::npos) << e;
  EXPECT_NE(e.find("\"foggy\""), std::string::npos) << e;

  std::string path = kValid;
  replace(path, "sim/scenes/fig11a_sparse.yaml", "sim/scenes/nope.yaml");
  e = error_of("path", path);
  EXPECT_NE(e.find("scenes[0].path"), std::string::npos) << e;
  EXPECT_NE(e.find("nope.yaml"), std::string::npos) << e;
}

TEST(SuiteLoader, UnknownSceneInRunAndMap) {
  std::string run = kValid;
  replace(run, "scenes: [fig11a_sparse], methods", "scenes: [fig12], methods");
  std::string e = error_of("run_scene", run);
  EXPECT_NE(e.find("runs[0].scenes[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("\"fig12\""), std::string::npos) << e;

  std::string map = kValid;
  replace(map, "{scene: fig11a_sparse, m: 4}", "{scene: fig11a_sparse, m: zero}");
  e = error_of("map", map);
  EXPECT_NE(e.find("maps[0].m"), std::string::npos) << e;
  EXPECT_NE(e.find("\"zero\""), std::string::npos) << e;
}

TEST(SuiteLoader, NotYamlAndMissingFile) {
  EXPECT_NE(error_of("broken", "name: [unclosed\n").find("not valid YAML"), std::string::npos);
  try {
    load_suite("/nonexistent/suite.yaml", TOFPIPE_SOURCE_DIR);
    FAIL() << "loaded a missing file";
  } catch (const SuiteError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/suite.yaml"), std::string::npos);
  }
}

TEST(SuiteLoader, RepositorySuitesLoad) {
  for (const char* name : {"full", "ci"}) {
    const auto suite = load_suite(
        std::string(TOFPIPE_SOURCE_DIR) + "/bench/suites/" + name + ".yaml", TOFPIPE_SOURCE_DIR);
    EXPECT_EQ(suite.name, name);
    EXPECT_FALSE(suite.runs.empty());
    EXPECT_TRUE(suite.stability.enabled);
  }
}

}  // namespace
