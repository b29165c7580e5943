// End-to-end test of issue 5's pipeline (docs/pipeline.md): `tofpipe calibrate` records the table
// of a small mirror wall's camera (sim/scenes/mirror_wall.yaml cropped to 64×48, its three-return
// band included, seed 000 Fig. 6), then `tofpipe launch launch/sim.yaml` runs sim → calibration →
// range → file writer / monitor as separate processes for a few seconds while a forked subscriber
// collects /moments, /range and /ground_truth. Checked:
//   * frames arrive on /moments (and /range) with increasing sequences and capture stamps that
//     match ground-truth frames (header propagation, issue 5 conventions);
//   * the calibrated moments agree in phase with the ground truth's returns,
//     b_j = Σ_k w_k·exp(i·j·2π·f·2r_k/c) (seed 000 Sec. 3.1, b_j = ∫h(φ)e^{ijφ}dφ with
//     φ = 2πfτ, τ = 2r/c): RMS phase error over j = 1..m below a bound that the uncalibrated
//     pipeline (identity table: the fixed pattern left in) does not meet;
//   * range MAE against the ground-truth first-surface range below a bound, no NaN anywhere;
//   * the file writer wrote files;
//   * bad input: a table file that is not an EXR, a table for another sensor size, a missing
//     table, a calibration setup that saturates (table rejected, nothing written) — each a clear
//     error and exit code.
// The fixture starts RouDi if none runs; the test process never registers with RouDi (the
// subscriber is a forked child writing a report file), as in sim_node_test.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "process_helpers.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/transport/roudi.hpp"
#include "tofpipe/transport/transport.hpp"

namespace tofpipe::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr std::uint32_t kWidth = 64, kHeight = 48;
// Measured on the 64×48 crop (docs/pipeline.md "End-to-end test"); bounds with margin.
constexpr double kMaxPhaseRmsRad = 0.05;  // calibrated b_j phase vs the returns' b_j [rad]
constexpr double kMaxRangeMaeM = 0.05;    // range MAE vs ground truth first-surface range [m]

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t pos = text.find(from); pos != std::string::npos;
       pos = text.find(from, pos + to.size())) {
    text.replace(pos, from.size(), to);
  }
  return text;
}

/// sim/scenes/mirror_wall.yaml at width × height with camera `camera` (a name of this run only).
std::string small_mirror_wall(const std::string& camera, std::uint32_t width,
                              std::uint32_t height) {
  std::string text = read_text(source_path("sim/scenes/mirror_wall.yaml"));
  text = replace_all(text, "width: 320", "width: " + std::to_string(width));
  text = replace_all(text, "height: 240", "height: " + std::to_string(height));
  return replace_all(text, "tof0", camera);
}

/// True if the pipeline of launch/sim.yaml runs a node of this type (the chain grows as the
/// nodes land: launch/include/pipeline.yaml).
bool pipeline_runs(const std::string& type) {
  return read_text(source_path("launch/include/pipeline.yaml")).find("type: " + type + "\n") !=
         std::string::npos;
}

/// Truth of one frame that the checks need (64×48: small enough to keep many).
struct Truth {
  std::vector<float> range_m;
  std::vector<std::uint8_t> return_count;
  std::vector<float> returns_range_m, returns_weight;  // planar per return
};

/// The forked subscriber: collects /moments, /range and /ground_truth for `seconds` (or until
/// `<report>.stop` exists: the launch has ended), matches
/// them by stamp_capture_ns and writes one line per frame to `report`, then "done". Never
/// returns.
[[noreturn]] void subscriber_child(const std::string& camera, const std::string& report,
                                   double seconds) {
  std::FILE* out = std::fopen(report.c_str(), "w");
  if (out == nullptr) ::_exit(10);
  transport::InitOptions init;
  init.app_name = "sim_pipeline_test_sub_" + std::to_string(::getpid());
  if (!transport::init(init)) {
    std::fprintf(out, "init failed\n");
    std::fclose(out);
    ::_exit(11);
  }
  const std::string prefix = "/tofpipe/" + camera;
  auto moments_sub =
      transport::Subscriber<msgs::MomentFrame>::create(prefix + "/moments", {.queue_capacity = 2});
  auto range_sub =
      transport::Subscriber<msgs::RangeFrame>::create(prefix + "/range", {.queue_capacity = 2});
  auto truth_sub = transport::Subscriber<msgs::GroundTruth>::create(prefix + "/ground_truth",
                                                                    {.queue_capacity = 2});
  if (!moments_sub || !range_sub || !truth_sub) {
    std::fprintf(out, "subscribe failed\n");
    std::fclose(out);
    ::_exit(12);
  }
  std::fprintf(out, "ready\n");
  std::fflush(out);

  struct Moments {
    std::uint64_t sequence = 0, stamp = 0;
    double f = 0;
    std::uint32_t m = 0;
    std::vector<std::complex<float>> b;  // b_1..b_m, planar per j (j − 1)
    std::vector<std::uint8_t> status;
    std::size_t non_finite = 0;
  };
  struct Range {
    std::uint64_t sequence = 0, stamp = 0;
    std::vector<float> range_m;
    std::vector<std::uint8_t> status;
    std::size_t non_finite = 0;
  };
  std::map<std::uint64_t, Truth> truths;
  std::vector<Moments> moments;
  std::vector<Range> ranges;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  const std::string stop_file = report + ".stop";  // the parent: the launch has ended
  while (std::chrono::steady_clock::now() < deadline && !fs::exists(stop_file)) {
    truth_sub.value().wait_for_data(10ms);
    while (auto s = truth_sub.value().take()) {
      const msgs::GroundTruth& g = *s.value();
      const std::size_t n = std::size_t(g.width) * g.height;
      Truth t;
      t.range_m.assign(g.range_m.begin(), g.range_m.begin() + n);
      t.return_count.assign(g.return_count.begin(), g.return_count.begin() + n);
      t.returns_range_m.assign(g.returns_range_m.begin(),
                               g.returns_range_m.begin() + msgs::Limits::MAX_RETURNS * n);
      t.returns_weight.assign(g.returns_weight.begin(),
                              g.returns_weight.begin() + msgs::Limits::MAX_RETURNS * n);
      truths[g.header.stamp_capture_ns] = std::move(t);
    }
    while (auto s = moments_sub.value().take()) {
      const msgs::MomentFrame& f = *s.value();
      const std::size_t n = std::size_t(f.width) * f.height;
      Moments m;
      m.sequence = f.header.sequence;
      m.stamp = f.header.stamp_capture_ns;
      m.f = f.base_frequency_hz;
      m.m = f.m;
      for (std::uint32_t k = 1; k <= f.m; ++k) {
        for (std::size_t p = 0; p < n; ++p) {
          m.b.emplace_back(f.moments_re[k * n + p], f.moments_im[k * n + p]);
        }
      }
      m.status.assign(f.status.begin(), f.status.begin() + n);
      for (std::size_t i = 0; i < (f.m + 1) * n; ++i) {
        if (!std::isfinite(f.moments_re[i]) || !std::isfinite(f.moments_im[i])) ++m.non_finite;
      }
      moments.push_back(std::move(m));
    }
    while (auto s = range_sub.value().take()) {
      const msgs::RangeFrame& f = *s.value();
      const std::size_t n = std::size_t(f.width) * f.height;
      Range r;
      r.sequence = f.header.sequence;
      r.stamp = f.header.stamp_capture_ns;
      r.range_m.assign(f.range_m.begin(), f.range_m.begin() + n);
      r.status.assign(f.status.begin(), f.status.begin() + n);
      for (std::size_t p = 0; p < n; ++p) {
        for (const float v :
             {f.range_m[p], f.amplitude[p], f.direct[p], f.indirect[p], f.confidence[p]}) {
          if (!std::isfinite(v)) ++r.non_finite;
        }
      }
      ranges.push_back(std::move(r));
    }
  }
  // Match by capture stamp and measure.
  for (const Moments& m : moments) {
    const auto t = truths.find(m.stamp);
    double sum2 = 0;
    std::size_t used = 0;
    if (t != truths.end()) {
      const std::size_t n = m.status.size();
      for (std::size_t p = 0; p < n; ++p) {
        const bool valid = m.status[p] == std::uint8_t(core::PixelStatus::ok) ||
                           m.status[p] == std::uint8_t(core::PixelStatus::biased);
        if (!valid || t->second.return_count[p] == 0) continue;
        for (std::uint32_t k = 1; k <= m.m; ++k) {
          std::complex<double> truth = 0;
          for (std::uint32_t r = 0; r < msgs::Limits::MAX_RETURNS; ++r) {
            const double w = t->second.returns_weight[r * n + p];
            if (w <= 0) continue;
            const double path_m = 2.0 * t->second.returns_range_m[r * n + p];
            truth += w * std::polar(1.0, core::kTwoPi * k * m.f * path_m / core::kSpeedOfLight);
          }
          const double e = std::arg(std::complex<double>(m.b[(k - 1) * n + p]) / truth);
          sum2 += e * e;
        }
        ++used;
      }
    }
    std::fprintf(out, "moments %llu %llu %d %zu %.6f %zu\n",
                 static_cast<unsigned long long>(m.sequence),
                 static_cast<unsigned long long>(m.stamp), t != truths.end() ? 1 : 0, used,
                 used > 0 ? std::sqrt(sum2 / double(used * m.m)) : -1.0, m.non_finite);
  }
  for (const Range& r : ranges) {
    const auto t = truths.find(r.stamp);
    double sum = 0;
    std::size_t used = 0;
    if (t != truths.end()) {
      for (std::size_t p = 0; p < r.range_m.size(); ++p) {
        // Usable range: ok, biased moments (Sec. 4.3) or returns merged into one.
        const auto st = static_cast<core::PixelStatus>(r.status[p]);
        const bool usable = st == core::PixelStatus::ok || st == core::PixelStatus::biased ||
                            st == core::PixelStatus::merged_returns;
        if (!usable || t->second.return_count[p] == 0) continue;
        sum += std::abs(double(r.range_m[p]) - double(t->second.range_m[p]));
        ++used;
      }
    }
    std::fprintf(out, "range %llu %llu %d %zu %.6f %zu\n",
                 static_cast<unsigned long long>(r.sequence),
                 static_cast<unsigned long long>(r.stamp), t != truths.end() ? 1 : 0, used,
                 used > 0 ? sum / double(used) : -1.0, r.non_finite);
  }
  std::fprintf(out, "done %zu %zu %zu\n", moments.size(), ranges.size(), truths.size());
  std::fclose(out);
  ::_exit(0);
}

/// One line of the report.
struct FrameLine {
  std::uint64_t sequence = 0, stamp = 0;
  bool matched = false;
  std::size_t used = 0;
  double error = 0;  // moments: b_j phase RMS over j = 1..m [rad]; range: MAE [m]
  std::size_t non_finite = 0;
};

struct Report {
  std::vector<FrameLine> moments, ranges;
  bool done = false;
};

Report parse_report(const std::string& path) {
  Report r;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string kind;
    fields >> kind;
    if (kind == "moments" || kind == "range") {
      FrameLine f;
      int matched = 0;
      fields >> f.sequence >> f.stamp >> matched >> f.used >> f.error >> f.non_finite;
      f.matched = matched != 0;
      (kind == "moments" ? r.moments : r.ranges).push_back(f);
    } else if (kind == "done") {
      r.done = true;
    }
  }
  return r;
}

class SimPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto roudi = transport::RoudiProcess::ensure_running();
    ASSERT_TRUE(roudi.has_value()) << roudi.error().message();
    roudi_ = new transport::RoudiProcess(std::move(roudi).value());
  }
  static void TearDownTestSuite() {
    // The subscriber children end with _exit (no deregistration): give RouDi's monitoring
    // (1.5 s) time to remove the last one, or RouDi's shutdown asserts trying to kill it.
    if (roudi_ != nullptr && roudi_->owns_child()) std::this_thread::sleep_for(2s);
    if (roudi_ != nullptr && roudi_->owns_child()) roudi_->stop();
    delete roudi_;
    roudi_ = nullptr;
  }
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tofpipe_sim_pipeline_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    camera_ = "pipe" + std::to_string(::getpid());
    scene_path_ = (dir_ / "mirror_wall_small.yaml").string();
    std::ofstream(scene_path_) << small_mirror_wall(camera_, kWidth, kHeight);
    table_path_ = (dir_ / "table.exr").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  launcher::CapturedRun calibrate(const std::string& scene, const std::string& table,
                                  std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"calibrate", "--scene", scene, "--out",
                                  table,       "--takes", "10",  "--no-progress"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_tofpipe(args, 60s);
  }

  /// Runs launch/sim.yaml on the small scene for `seconds` with a forked subscriber; returns the
  /// launcher's run and fills `report`.
  launcher::CapturedRun run_pipeline(double seconds, Report& report,
                                     std::vector<std::string> extra = {}) {
    const std::string report_path = (dir_ / "report.txt").string();
    const pid_t child = ::fork();
    if (child == 0) subscriber_child(camera_, report_path, seconds + 4.0);
    for (int i = 0; i < 500 && read_text(report_path).find("ready") == std::string::npos; ++i)
      std::this_thread::sleep_for(10ms);
    std::vector<std::string> args{"launch", source_path("launch/sim.yaml"), "--duration",
                                  std::to_string(seconds), "scene:=" + scene_path_,
                                  "camera:=" + camera_, "out_dir:=" + (dir_ / "out").string(),
                                  "plan_topic:=/" + camera_ + "/plan",
                                  // ctest runs tests side by side: on cores that are never idle
                                  // for the few seconds of the run, SCHED_IDLE sim workers and
                                  // file writer (the defaults) could starve.
                                  "sim_scheduling:=normal", "writer_scheduling:=normal"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto run = run_tofpipe(args, std::chrono::seconds(static_cast<int>(seconds) + 40));
    std::ofstream(report_path + ".stop") << "stop\n";
    int status = 0;
    ::waitpid(child, &status, 0);
    report = parse_report(report_path);
    return run;
  }

  static transport::RoudiProcess* roudi_;
  fs::path dir_;
  std::string camera_;
  std::string scene_path_;
  std::string table_path_;
};
transport::RoudiProcess* SimPipeline::roudi_ = nullptr;

TEST_F(SimPipeline, CalibrateWritesAValidatedTableAndRejectsASaturatingSetup) {
  auto run = calibrate(scene_path_, table_path_);
  ASSERT_EQ(run.exit_code, runtime::kExitOk) << run.output;
  EXPECT_TRUE(fs::exists(table_path_));
  EXPECT_NE(run.output.find("takes: "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("table OK"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("c4 "), std::string::npos) << "a row per moment:\n" << run.output;

  // A setup 100× brighter saturates every pixel: the table is rejected, nothing is written.
  const std::string bright = (dir_ / "bright_calibration.yaml").string();
  std::ofstream(bright) << replace_all(read_text(source_path("sim/scenes/calibration.yaml")),
                                       "weight: 0.6", "weight: 60");
  const std::string rejected = (dir_ / "rejected.exr").string();
  run = calibrate(scene_path_, rejected, {"--calibration-scene", bright});
  EXPECT_EQ(run.exit_code, runtime::kExitRuntimeFailure) << run.output;
  EXPECT_NE(run.output.find("REJECTED"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("saturated"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(rejected));

  // A missing scene is a usage error naming the file.
  run = calibrate((dir_ / "no_such_scene.yaml").string(), rejected);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("no_such_scene.yaml"), std::string::npos) << run.output;
}

TEST_F(SimPipeline, CalibrationNodeRejectsBadTablesWithAClearError) {
  const std::string node = std::string(TOFPIPE_BINARY_DIR) + "/bin/tofpipe_node_calibration";
  // Not an EXR file.
  const std::string garbage = (dir_ / "garbage.exr").string();
  std::ofstream(garbage) << "this is not an OpenEXR file\n";
  auto run = launcher::run_and_capture(
      {node, "--name", "calibration_bad", "-p", "camera:=" + camera_, "-p", "table:=" + garbage},
      {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("garbage.exr"), std::string::npos) << run.output;
  // Missing: the error says how to record one.
  run =
      launcher::run_and_capture({node, "--name", "calibration_missing", "-p", "camera:=" + camera_,
                                 "-p", "table:=" + (dir_ / "missing.exr").string()},
                                {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("tofpipe calibrate"), std::string::npos) << run.output;
  // Neither a table nor uncalibrated:=true.
  run = launcher::run_and_capture(
      {node, "--name", "calibration_none", "-p", "camera:=" + camera_, "--check-params"}, {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("uncalibrated"), std::string::npos) << run.output;

  // A valid table of another sensor size (32×24): the node fails at the first frame naming both
  // sizes, exit 2, and the launcher stops the graph with 2 (a config error is not retried).
  const std::string other_scene = (dir_ / "mirror_wall_32x24.yaml").string();
  std::ofstream(other_scene) << small_mirror_wall(camera_, 32, 24);
  const std::string other_table = (dir_ / "table_32x24.exr").string();
  ASSERT_EQ(calibrate(other_scene, other_table).exit_code, runtime::kExitOk);
  Report report;
  run = run_pipeline(8.0, report, {"table:=" + other_table});
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("32×24"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("64×48"), std::string::npos) << run.output;
  EXPECT_TRUE(report.moments.empty());
}

TEST_F(SimPipeline, RangeStreamsFromTheSimCalibratedAndAccurate) {
  const auto calibrated = calibrate(scene_path_, table_path_);
  ASSERT_EQ(calibrated.exit_code, runtime::kExitOk) << calibrated.output;
  Report report;
  const auto run = run_pipeline(5.0, report, {"table:=" + table_path_});
  EXPECT_EQ(run.exit_code, runtime::kExitOk) << run.output;
  ASSERT_TRUE(report.done) << run.output;

  // Moments: frames arrive, sequences increase, stamps match ground truth, b_1 phase is right.
  ASSERT_GE(report.moments.size(), 5U) << run.output;
  double worst_phase = 0;
  std::size_t matched = 0;
  for (std::size_t i = 0; i < report.moments.size(); ++i) {
    const FrameLine& f = report.moments[i];
    if (i > 0) {
      EXPECT_GT(f.sequence, report.moments[i - 1].sequence) << "sequence went back";
    }
    EXPECT_EQ(f.non_finite, 0U) << "moments frame " << f.sequence;
    if (!f.matched) continue;
    ++matched;
    EXPECT_GT(f.used, kWidth * kHeight / 2) << "most pixels ok in frame " << f.sequence;
    worst_phase = std::max(worst_phase, f.error);
  }
  EXPECT_GE(matched, report.moments.size() - 2) << "moment stamps match ground-truth stamps";
  std::printf("sim pipeline: %zu moment frames, %zu matched, worst b_j phase RMS %.4f rad\n",
              report.moments.size(), matched, worst_phase);
  EXPECT_LT(worst_phase, kMaxPhaseRmsRad);

  // Range (the range node).
  if (!pipeline_runs("range")) {
    GTEST_SKIP() << "launch/include/pipeline.yaml runs no range node yet: the range and "
                    "file-writer checks are skipped";
  }
  ASSERT_GE(report.ranges.size(), 5U) << run.output;
  double worst_mae = 0;
  matched = 0;
  for (std::size_t i = 0; i < report.ranges.size(); ++i) {
    const FrameLine& f = report.ranges[i];
    if (i > 0) {
      EXPECT_GT(f.sequence, report.ranges[i - 1].sequence) << "sequence went back";
    }
    EXPECT_EQ(f.non_finite, 0U) << "range frame " << f.sequence;
    if (!f.matched) continue;
    ++matched;
    EXPECT_GT(f.used, kWidth * kHeight / 2) << "most pixels usable in range frame " << f.sequence;
    worst_mae = std::max(worst_mae, f.error);
  }
  EXPECT_GE(matched, report.ranges.size() - 2) << "range stamps match ground-truth stamps";
  std::printf("sim pipeline: %zu range frames, %zu matched, worst MAE %.4f m\n",
              report.ranges.size(), matched, worst_mae);
  EXPECT_LT(worst_mae, kMaxRangeMaeM);

  if (!pipeline_runs("file_writer")) {
    GTEST_SKIP() << "launch/include/pipeline.yaml runs no file_writer node yet: the file-output "
                    "check is skipped";
  }
  std::size_t files = 0;
  if (fs::exists(dir_ / "out")) {
    for (const auto& e : fs::recursive_directory_iterator(dir_ / "out")) {
      if (e.is_regular_file() && e.file_size() > 0) ++files;
    }
  }
  EXPECT_GT(files, 0U) << "the file writer wrote nothing under " << (dir_ / "out") << "\n"
                       << run.output;
}

TEST_F(SimPipeline, WithoutTheTableTheFirstMomentPhaseIsWorse) {
  // The control for the phase bound above: an identity table leaves the fixed pattern and the
  // phase scheme's offset in b_1.
  Report report;
  const auto run = run_pipeline(3.0, report, {"table:=", "uncalibrated:=true"});
  EXPECT_EQ(run.exit_code, runtime::kExitOk) << run.output;
  double best_phase = 1e9;
  for (const FrameLine& f : report.moments) {
    if (f.matched && f.used > 0) best_phase = std::min(best_phase, f.error);
  }
  ASSERT_LT(best_phase, 1e9) << "no matched moment frame\n" << run.output;
  std::printf("sim pipeline uncalibrated: best b_j phase RMS %.4f rad\n", best_phase);
  EXPECT_GT(best_phase, kMaxPhaseRmsRad);
}

}  // namespace
}  // namespace tofpipe::testing
