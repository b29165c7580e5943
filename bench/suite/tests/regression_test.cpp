// CI regression of `tofpipe bench` (issue 6 §4): runs the CI suite (bench/suites/ci.yaml) with the
// built `tofpipe` binary and checks every accuracy threshold of bench/suites/ci_thresholds.yaml
// (the full run's values plus a margin, bench/suites/make_ci_thresholds.py). Never timings.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Row = std::map<std::string, std::string>;

std::vector<Row> read_csv(const fs::path& path) {
  std::ifstream file(path);
  std::vector<Row> rows;
  std::string line;
  if (!std::getline(file, line)) return rows;
  std::vector<std::string> header;
  for (std::stringstream s(line); std::getline(s, line, ',');) header.push_back(line);
  while (std::getline(file, line)) {
    Row row;
    std::stringstream s(line);
    std::string field;
    for (const auto& name : header) {
      if (!std::getline(s, field, ',')) field.clear();
      row[name] = field;
    }
    rows.push_back(row);
  }
  return rows;
}

double number(const Row& row, const std::string& key) {
  const auto it = row.find(key);
  return it == row.end() || it->second.empty() ? NAN : std::stod(it->second);
}

class BenchRegression : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = fs::temp_directory_path() / ("bench_regression_" + std::to_string(::getpid()));
    fs::remove_all(out_);
    const std::string command = std::string(TOFPIPE_BINARY_DIR) + "/bin/tofpipe bench --suite " +
                                TOFPIPE_SOURCE_DIR + "/bench/suites/ci.yaml --out " +
                                out_.string() + " --no-charts --quiet";
    status_ = std::system(command.c_str());
    results_ = read_csv(out_ / "results.csv");
    stability_ = read_csv(out_ / "stability.csv");
  }
  static void TearDownTestSuite() { fs::remove_all(out_); }

  static inline fs::path out_;
  static inline int status_ = -1;
  static inline std::vector<Row> results_, stability_;
};

TEST_F(BenchRegression, RunsAndWritesEveryFile) {
  ASSERT_EQ(status_, 0);
  for (const char* file : {"results.csv", "errors.csv", "stability.csv", "results.json"})
    EXPECT_TRUE(fs::exists(out_ / file)) << file;
  EXPECT_FALSE(results_.empty());
  EXPECT_FALSE(stability_.empty());
  for (const auto& row : results_) {
    const double valid = number(row, "valid_fraction");
    EXPECT_TRUE(valid >= 0 && valid <= 1) << row.at("scene") << " " << row.at("method");
    for (const char* share :
         {"all_within_1cm", "all_within_2cm", "all_within_5cm", "all_outlier_10cm"}) {
      const double x = number(row, share);
      if (number(row, "valid_fraction") > 0) {
        EXPECT_TRUE(x >= 0 && x <= 1) << share;
      }
    }
    EXPECT_GT(number(row, "crlb_range_m"), 0) << row.at("scene");
  }
}

TEST_F(BenchRegression, AccuracyWithinThresholds) {
  ASSERT_EQ(status_, 0);
  const YAML::Node t =
      YAML::LoadFile(std::string(TOFPIPE_SOURCE_DIR) + "/bench/suites/ci_thresholds.yaml");
  ASSERT_TRUE(t["results"] && t["results"].size() > 0);
  int checked = 0;
  for (const auto& entry : t["results"]) {
    const std::string scene = entry["scene"].as<std::string>(),
                      method = entry["method"].as<std::string>();
    const std::string m = entry["m"].as<std::string>(), snr = entry["snr_level"].as<std::string>();
    const double f = entry["base_frequency_hz"].as<double>();
    const Row* match = nullptr;
    for (const auto& row : results_)
      if (row.at("scene") == scene && row.at("method") == method && row.at("m") == m &&
          std::abs(number(row, "base_frequency_hz") - f) < 1 &&
          (row.at("snr_level") == snr ||
           (snr != "scene" && row.at("snr_level") != "scene" &&
            std::abs(number(row, "snr_level") - std::stod(snr)) < 1e-9)))
        match = &row;
    const std::string what = scene + " " + method + " m=" + m + " snr=" + snr;
    ASSERT_NE(match, nullptr) << "no result row for " << what;
    for (const auto& limit : entry) {
      const std::string key = limit.first.as<std::string>();
      if (key.rfind("max_", 0) != 0 && key.rfind("min_", 0) != 0) continue;
      const std::string field = key.substr(4);
      const double value = number(*match, field), bound = limit.second.as<double>();
      ASSERT_FALSE(std::isnan(value)) << what << ": " << field << " is empty";
      if (key[1] == 'a')
        EXPECT_LE(value, bound) << what << ": " << field;
      else
        EXPECT_GE(value, bound) << what << ": " << field;
      ++checked;
    }
  }
  ASSERT_TRUE(t["stability"]);
  for (const auto& entry : t["stability"]) {
    const Row* match = nullptr;
    for (const auto& row : stability_)
      if (row.at("map") == entry["map"].as<std::string>() &&
          row.at("method") == entry["method"].as<std::string>() &&
          row.at("m") == entry["m"].as<std::string>() &&
          std::abs(number(row, "separation_m") - entry["separation_m"].as<double>()) < 1e-9 &&
          std::abs(number(row, "snr") - entry["snr"].as<double>()) < 1e-9 &&
          std::abs(number(row, "relative_strength") - entry["relative_strength"].as<double>()) <
              1e-9)
        match = &row;
    const std::string what = entry["map"].as<std::string>() + " " +
                             entry["method"].as<std::string>() +
                             " sep=" + entry["separation_m"].as<std::string>();
    ASSERT_NE(match, nullptr) << "no stability row for " << what;
    for (const char* field : {"success_rate", "success_rate_both"}) {
      const std::string key = std::string("min_") + field;
      if (!entry[key]) continue;
      EXPECT_GE(number(*match, field), entry[key].as<double>()) << what << ": " << field;
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
}

}  // namespace
