// `tofpipe moments`: JSON-lines and CSV input, bad lines named by file/line/field/value without
// losing the good ones, exit code through CLI11, and the known answers of
// ../shared/vectors/moments.jsonl (validity, λ_min, Pisarenko returns) through the command.
#include "moments_command.hpp"

#include <gtest/gtest.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

// The known-answer vectors live next to the repository (../shared/vectors).
#ifndef TOFPIPE_VECTORS_DIR
#define TOFPIPE_VECTORS_DIR TOFPIPE_SOURCE_DIR "/../shared/vectors"
#endif

namespace tofpipe::cli {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> numbers_after(const std::string& text, const std::string& key) {
  std::vector<double> values;
  const std::regex re("\"" + key + "\":\\s*(-?[0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    values.push_back(std::stod((*it)[1]));
  return values;
}

std::string run(const std::string& input, int& bad, const MomentsOptions& options = {},
                std::string* errors = nullptr) {
  std::istringstream in(input);
  std::ostringstream out, err;
  bad = run_moments(options, in, "pixels.jsonl", out, err);
  if (errors) *errors = err.str();
  return out.str();
}

// Two returns at φ = 1.0 and 2.5 with weights 1.0 and 0.5, m = 3: b_j = Σ w e^{ijφ}.
std::string two_dirac_json(double f) {
  std::ostringstream s;
  s.precision(17);
  s << "{\"m\":3,\"f\":" << f << ",\"id\":\"px7\",\"b\":[";
  for (int j = 0; j <= 3; ++j) {
    const double re = std::cos(j * 1.0) + 0.5 * std::cos(j * 2.5);
    const double im = j == 0 ? 0.0 : std::sin(j * 1.0) + 0.5 * std::sin(j * 2.5);
    s << (j ? "," : "") << "[" << re << "," << im << "]";
  }
  s << "]}";
  return s.str();
}

TEST(MomentsCommand, JsonLineGivesValidityLambdaAndPisarenkoReturns) {
  int bad = -1;
  const std::string out = run(two_dirac_json(23e6) + "\n", bad);
  EXPECT_EQ(bad, 0);
  const auto lines = lines_of(out);
  ASSERT_EQ(lines.size(), 1u);
  const std::string& j = lines[0];
  EXPECT_NE(j.find("\"line\":1"), std::string::npos);
  EXPECT_NE(j.find("\"id\":\"px7\""), std::string::npos);
  EXPECT_NE(j.find("\"valid\":true"), std::string::npos);
  const auto lambda = numbers_after(j, "lambda_min");
  ASSERT_EQ(lambda.size(), 1u);
  EXPECT_NEAR(lambda[0], 0.0, 1e-9);  // two Diracs, m = 3: B singular (Theorem 2)
  const std::string pisarenko =
      j.substr(j.find("\"pisarenko\""), j.find("\"mese\"") - j.find("\"pisarenko\""));
  const auto phases = numbers_after(pisarenko, "phase");
  ASSERT_EQ(phases.size(), 2u) << j;
  EXPECT_NEAR(phases[0], 1.0, 1e-7);
  EXPECT_NEAR(phases[1], 2.5, 1e-7);
  const auto ranges = numbers_after(pisarenko, "range");
  ASSERT_GE(ranges.size(), 2u);
  EXPECT_NEAR(ranges[0], 299792458.0 * 1.0 / (4 * std::numbers::pi * 23e6), 1e-6);
  const auto weights = numbers_after(pisarenko, "weight");
  ASSERT_EQ(weights.size(), 2u);
  EXPECT_NEAR(weights[0], 1.0, 1e-7);
  EXPECT_NEAR(weights[1], 0.5, 1e-7);
  // Sec. 5.1: direct = the first return, indirect = the rest.
  EXPECT_NEAR(numbers_after(pisarenko, "direct").at(0), 1.0, 1e-7);
  EXPECT_NEAR(numbers_after(pisarenko, "indirect").at(0), 0.5, 1e-7);
  EXPECT_NEAR(ranges.back(), ranges[0], 1e-9);  // the block's "range" is the first return's
  // MESE of the biased moments (Sec. 4.3, 5.3): its first peak sits at the first return.
  const auto mese = j.substr(j.find("\"mese\":{"));
  const auto mese_phase = numbers_after(mese, "phase");
  ASSERT_EQ(mese_phase.size(), 1u) << j;
  EXPECT_NEAR(mese_phase[0], 1.0, 0.02);
  EXPECT_NEAR(numbers_after(mese, "range").at(0),
              299792458.0 * mese_phase[0] / (4 * std::numbers::pi * 23e6), 1e-9);
}

TEST(MomentsCommand, CsvAndJsonMixedWithBadLinesLosesNothingGood) {
  const std::string input =
      "# comment line\n" + two_dirac_json(23e6) + "\n" +
      "{\"m\":\"three\",\"f\":23e6,\"b\":[[1,0],[0,0],[0,0],[0,0]]}\n" +  // line 3: bad m
      "2,23e6,1.5,0,0.2,0.1,0.05,-0.02\n" +                               // line 4: good CSV
      "2,23e6,1.5,0,0.2,abc,0.05,-0.02\n" +                               // line 5: bad im1
      "\n" +                                                              // line 6: empty
      "1,-5,1,0,0.5,0\n" +                                                // line 7: bad f
      "{\"m\":2,\"f\":23e6,\"b\":[[1,0],[0.1,0.1]]}\n" +                  // line 8: too few b
      "1,23e6,1,0.3,0.5,0\n";                                             // line 9: im0 ≠ 0
  int bad = 0;
  std::string errors;
  const std::string out = run(input, bad, {}, &errors);
  EXPECT_EQ(bad, 5);
  const auto lines = lines_of(out);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[0].find("\"line\":2"), std::string::npos);
  EXPECT_NE(lines[1].find("\"line\":4"), std::string::npos);
  EXPECT_NE(lines[1].find("\"valid\":true"), std::string::npos);
  const auto messages = lines_of(errors);
  ASSERT_EQ(messages.size(), 5u) << errors;
  EXPECT_NE(messages[0].find("pixels.jsonl:3: field 'm'"), std::string::npos) << messages[0];
  EXPECT_NE(messages[0].find("three"), std::string::npos) << messages[0];
  EXPECT_NE(messages[1].find("pixels.jsonl:5: field 'im1'"), std::string::npos) << messages[1];
  EXPECT_NE(messages[1].find("'abc'"), std::string::npos);
  EXPECT_NE(messages[2].find("pixels.jsonl:7: field 'f'"), std::string::npos) << messages[2];
  EXPECT_NE(messages[2].find("'-5'"), std::string::npos);
  EXPECT_NE(messages[3].find("pixels.jsonl:8: field 'b'"), std::string::npos) << messages[3];
  EXPECT_NE(messages[4].find("pixels.jsonl:9: field 'im0'"), std::string::npos) << messages[4];
}

TEST(MomentsCommand, InvalidMeasurementIsReportedNotRejected) {
  // |b1| > b0 cannot come from a non-negative h (Prop. 1): a valid line, flagged invalid.
  int bad = 0;
  MomentsOptions options;
  options.bias = false;
  const std::string out = run("1,23e6,1,0,1.5,0\n", bad, options);
  EXPECT_EQ(bad, 0);
  EXPECT_NE(out.find("\"valid\":false"), std::string::npos) << out;
  EXPECT_NE(out.find("\"status\":\"invalid_measurement\""), std::string::npos) << out;
  const auto lambda = numbers_after(out, "lambda_min");
  ASSERT_EQ(lambda.size(), 1u);
  EXPECT_NEAR(lambda[0], -0.5, 1e-9);  // eigenvalues of [[1, 1.5], [1.5, 1]]: −0.5, 2.5
}

TEST(MomentsCommand, DensitySamplesIntegrateToB0) {
  MomentsOptions options;
  options.density_samples = 4096;
  int bad = 0;
  const std::string out = run("2,23e6,1.5,0,0.2,0.1,0.05,-0.02\n", bad, options);
  ASSERT_EQ(bad, 0);
  const auto pos = out.find("\"values\":[");
  ASSERT_NE(pos, std::string::npos);
  std::istringstream values(out.substr(pos + 10));
  double sum = 0, v = 0;
  int count = 0;
  char sep = 0;
  while (values >> v) {
    sum += v;
    ++count;
    values >> sep;
    if (sep == ']') break;
  }
  EXPECT_EQ(count, 4096);
  // Theorem 1: the MESE reproduces b₀ (no biasing needed here: B is positive definite).
  EXPECT_NEAR(sum * 2 * std::numbers::pi / 4096, 1.5, 1e-6);
}

TEST(MomentsCommand, KnownAnswerVectors) {
  std::ifstream file(std::string(TOFPIPE_VECTORS_DIR) + "/moments.jsonl");
  ASSERT_TRUE(file) << TOFPIPE_VECTORS_DIR;
  std::string input;
  std::vector<std::string> expected;
  for (std::string line; std::getline(file, line);) {
    if (line.find("\"about\"") != std::string::npos) continue;
    input += "{\"f\":23e6," + line.substr(1) + "\n";
    expected.push_back(line);
  }
  int bad = 0;
  std::string errors;
  const auto out = lines_of(run(input, bad, {}, &errors));
  ASSERT_EQ(bad, 0) << errors;
  ASSERT_EQ(out.size(), expected.size());
  int sparse_checked = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::string& want = expected[i];
    const std::string& got = out[i];
    const bool valid = want.find("\"valid\": true") != std::string::npos;
    EXPECT_EQ(got.find("\"valid\":true") != std::string::npos, valid) << want << "\n" << got;
    const double lambda = numbers_after(want, "lambda_min").at(0);
    EXPECT_NEAR(numbers_after(got, "lambda_min").at(0), lambda, 1e-8 * (1 + std::fabs(lambda)))
        << want;
    if (want.find("\"kind\": \"sparse\"") != std::string::npos) {
      // Exactly sparse: Pisarenko phases = the known returns (Theorem 2).
      std::smatch match;
      ASSERT_TRUE(std::regex_search(want, match, std::regex("\"returns_phase\": \\[([^\\]]*)\\]")));
      std::vector<double> phases;
      std::istringstream list(match[1].str());
      for (std::string item; std::getline(list, item, ',');) phases.push_back(std::stod(item));
      std::sort(phases.begin(), phases.end());
      const auto pisarenko = got.substr(got.find("\"pisarenko\""));
      const auto found = numbers_after(pisarenko.substr(0, pisarenko.find("],\"range\"")), "phase");
      ASSERT_EQ(found.size(), phases.size()) << want << "\n" << got;
      for (std::size_t k = 0; k < phases.size(); ++k) EXPECT_NEAR(found[k], phases[k], 1e-6);
      ++sparse_checked;
    }
  }
  EXPECT_GT(sparse_checked, 10);
}

TEST(MomentsCommand, ThroughCli11WithFileAndExitCode) {
  const std::string path = std::string(TOFPIPE_BINARY_DIR) + "/moments_command_test_input.csv";
  {
    std::ofstream f(path);
    f << "m,f,re0,im0,re1,im1\n1,23e6,1,0,0.5,0.5\n1,23e6,1,0,zz,0\n";
  }
  CLI::App app("tofpipe");
  add_moments_command(app);
  std::ostringstream captured;
  auto* old = std::cout.rdbuf(captured.rdbuf());
  std::ostringstream captured_err;
  auto* old_err = std::cerr.rdbuf(captured_err.rdbuf());
  int exit_code = 0;
  try {
    app.parse(std::vector<std::string>{"8", "--density", path, "moments"});  // reversed argv
  } catch (const CLI::ParseError& e) {
    exit_code = e.get_exit_code();
  }
  std::cout.rdbuf(old);
  std::cerr.rdbuf(old_err);
  EXPECT_EQ(exit_code, 1);
  const auto lines = lines_of(captured.str());
  ASSERT_EQ(lines.size(), 1u) << captured.str();
  EXPECT_NE(lines[0].find("\"line\":2"), std::string::npos);
  EXPECT_NE(lines[0].find("\"values\":["), std::string::npos);
  EXPECT_NE(captured_err.str().find(path + ":3: field 're1'"), std::string::npos)
      << captured_err.str();

  CLI::App app2("tofpipe");
  add_moments_command(app2);
  try {
    app2.parse(std::vector<std::string>{"/nonexistent/file.csv", "moments"});
    FAIL() << "missing file accepted";
  } catch (const CLI::ParseError& e) {
    EXPECT_EQ(e.get_exit_code(), 2);
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace tofpipe::cli
