// Multi-process test of the file_writer and monitor nodes (docs/outputs.md), without the sim:
// `tofpipe launch` runs both on a camera of this run only; a forked child publishes 60 frames at
// 30 Hz of GroundTruth, RangeFrame and PointCloud with known errors through the real transport.
// Checked: the monitor's lines appear in the launch output with the exact MAE of the injected
// errors (usable and multipath pixels) and every frame matched to its ground truth; the file
// writer reports where its files went, and they exist and read back.
// The fixture starts RouDi if none runs; the test process itself never registers with RouDi.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "process_helpers.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/sim/exr_image.hpp"
#include "tofpipe/transport/roudi.hpp"
#include "tofpipe/transport/transport.hpp"

namespace tofpipe::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr std::uint32_t kWidth = 32, kHeight = 24;
constexpr int kFrames = 60;
// Injected errors [m]: rows v < 6 are multipath (true indirect/direct = 0.2) with +0.03 m; the
// other rows −0.01 m; column u = 0 is no_signal with +1 m (excluded from the MAE).
// Usable pixels: 6·31 = 186 multipath + 18·31 = 558 others → MAE (186·0.03 + 558·0.01)/744 =
// 0.015 m; multipath MAE 0.030 m; flagged 24/768 = 3.1 %.
constexpr double kUsableMaeMm = 15.0, kMultipathMaeMm = 30.0;

float true_range(std::uint32_t u, std::uint32_t v) {
  return 2.0F + 0.01F * u + 0.02F * v;
}
float range_error(std::uint32_t u, std::uint32_t v) {
  if (u == 0) return 1.0F;
  return v < 6 ? 0.03F : -0.01F;
}

class OutputNodes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    transport::RoudiOptions options;
    options.ready_timeout = 20s;
    auto roudi = transport::RoudiProcess::ensure_running(options);
    ASSERT_TRUE(roudi.has_value()) << roudi.error().message();
    roudi_ = new transport::RoudiProcess(std::move(roudi).value());
  }
  static void TearDownTestSuite() {
    if (roudi_ != nullptr && roudi_->owns_child()) roudi_->stop();
    delete roudi_;
    roudi_ = nullptr;
  }
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tofpipe_outputs_nodes_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    camera_ = "ot" + std::to_string(::getpid());
  }
  void TearDown() override { fs::remove_all(dir_); }

  static transport::RoudiProcess* roudi_;
  fs::path dir_;
  std::string camera_;
};
transport::RoudiProcess* OutputNodes::roudi_ = nullptr;

/// The forked publisher: waits for both nodes' subscriptions, then publishes kFrames frames of
/// ground truth, range and points at 30 Hz. Exit code 0, or where it failed.
[[noreturn]] void publisher_child(const std::string& camera) {
  transport::InitOptions init;
  init.app_name = "outputs_nodes_test_pub_" + std::to_string(::getpid());
  if (!transport::init(init)) ::_exit(11);
  const std::string prefix = "/tofpipe/" + camera;
  auto truth_pub = transport::Publisher<msgs::GroundTruth>::create(prefix + "/ground_truth");
  auto range_pub = transport::Publisher<msgs::RangeFrame>::create(prefix + "/range");
  auto points_pub = transport::Publisher<msgs::PointCloud>::create(prefix + "/points");
  if (!truth_pub || !range_pub || !points_pub) ::_exit(12);
  // ground_truth: only the monitor; points: only the file writer.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!(truth_pub->has_subscribers() && points_pub->has_subscribers() &&
           range_pub->has_subscribers())) {
    if (std::chrono::steady_clock::now() > deadline) ::_exit(13);
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(300ms);  // the range topic's second subscriber
  for (int k = 0; k < kFrames; ++k) {
    const std::uint64_t stamp = transport::monotonic_now_ns();
    auto truth = truth_pub->loan();
    auto range = range_pub->loan();
    auto points = points_pub->loan();
    if (!truth || !range || !points) ::_exit(14);
    msgs::GroundTruth& g = *truth.value();
    msgs::RangeFrame& r = *range.value();
    msgs::PointCloud& p = *points.value();
    g.header.stamp_capture_ns = r.header.stamp_capture_ns = p.header.stamp_capture_ns = stamp;
    g.header.sequence = r.header.sequence = p.header.sequence = static_cast<std::uint64_t>(k);
    g.width = r.width = p.width = kWidth;
    g.height = r.height = p.height = kHeight;
    for (std::uint32_t v = 0; v < kHeight; ++v) {
      for (std::uint32_t u = 0; u < kWidth; ++u) {
        const std::size_t i = std::size_t{v} * kWidth + u;
        g.range_m[i] = true_range(u, v);
        g.direct[i] = 1.0F;
        g.indirect[i] = v < 6 ? 0.2F : 0.0F;
        g.return_count[i] = 1;
        r.range_m[i] = true_range(u, v) + range_error(u, v);
        r.amplitude[i] = 50.0F + static_cast<float>(v);
        r.confidence[i] = 0.9F;
        r.status[i] = u == 0 ? 4 : 0;  // PixelStatus::no_signal / ok
        p.x[i] = 0.01F * static_cast<float>(u);
        p.y[i] = 0.01F * static_cast<float>(v);
        p.z[i] = r.range_m[i];
        p.intensity[i] = r.amplitude[i];
        p.confidence[i] = 0.9F;
        p.valid[i] = u == 0 ? 0 : 1;
      }
    }
    truth_pub->publish(std::move(truth.value()));
    range_pub->publish(std::move(range.value()));
    points_pub->publish(std::move(points.value()));
    std::this_thread::sleep_for(33ms);
  }
  std::this_thread::sleep_for(1500ms);  // a last monitor interval sees the final frames
  ::_exit(0);
}

TEST_F(OutputNodes, MonitorReportsTheInjectedErrorsAndTheWriterWritesReadableFiles) {
  const fs::path out_dir = dir_ / "out";
  const fs::path launch_file = dir_ / "outputs.yaml";
  std::ofstream(launch_file) << "nodes:\n"
                                "  - name: file_writer\n"
                                "    type: file_writer\n"
                                "    params: {camera: "
                             << camera_ << ", out_dir: " << out_dir.string()
                             << ", every_n: 10, formats: \"exr,png,pcd\"}\n"
                                "  - name: monitor\n"
                                "    type: monitor\n"
                                "    params: {camera: "
                             << camera_ << ", interval_s: 1}\n";
  BackgroundTofpipe launch({"launch", launch_file.string(), "--duration", "12", "--no-color"});
  ASSERT_TRUE(launch.wait_until(
      [](const std::string& out) {
        return out.find("[monitor] ") != std::string::npos &&
               out.find("statistics of") != std::string::npos &&
               out.find("writing every 10 frame(s)") != std::string::npos;
      },
      20s))
      << launch.output();

  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) publisher_child(camera_);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << launch.output();
  ASSERT_EQ(WEXITSTATUS(status), 0) << "publisher failed\n" << launch.output();
  EXPECT_EQ(launch.wait_exit(30s), 0) << launch.output();
  const std::string out = launch.output();

  // The monitor: its lines in the launch output, the MAE of exactly the injected errors.
  const auto usable = numbers_between(out, "| MAE ", " mm");
  const auto multipath = numbers_between(out, "| multipath MAE ", " mm");
  ASSERT_FALSE(usable.empty()) << out;
  ASSERT_FALSE(multipath.empty()) << out;
  for (const double mae : usable) EXPECT_NEAR(mae, kUsableMaeMm, 0.051) << out;
  for (const double mae : multipath) EXPECT_NEAR(mae, kMultipathMaeMm, 0.051) << out;
  EXPECT_NE(out.find("flagged 3.1% (no_signal 3.1%)"), std::string::npos) << out;
  // Every range frame of a window found its ground truth: each "truth a/b" has a = b.
  std::uint64_t matched_total = 0, frames_total = 0;
  for (std::size_t pos = out.find("| truth "); pos != std::string::npos;
       pos = out.find("| truth ", pos + 1)) {
    unsigned long long a = 0, b = 0;
    ASSERT_EQ(std::sscanf(out.c_str() + pos, "| truth %llu/%llu", &a, &b), 2) << out;
    EXPECT_EQ(a, b) << out;
    matched_total += a;
    frames_total += b;
  }
  EXPECT_EQ(matched_total, frames_total);
  EXPECT_GE(frames_total, static_cast<std::uint64_t>(kFrames - 3)) << out;  // a late drop at most

  // The file writer said where the files went; every written frame has its four files.
  EXPECT_NE(out.find("[file_writer] "), std::string::npos);
  const std::string first_exr = (out_dir / (camera_ + "_000000_depth.exr")).string();
  EXPECT_NE(out.find("first files written: " + first_exr), std::string::npos) << out;
  const auto written = numbers_between(out, "selected, ", " written");
  ASSERT_EQ(written.size(), 1U) << out;
  EXPECT_GE(written[0], 5.0) << out;  // 60 frames, every 10th
  int exr_files = 0;
  for (const auto& entry : fs::directory_iterator(out_dir)) {
    const std::string name = entry.path().filename().string();
    const std::string suffix = "_depth.exr";
    if (name.size() < suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    ++exr_files;
    const std::string stem =
        entry.path().string().substr(0, entry.path().string().size() - suffix.size());
    for (const char* sibling : {"_depth.png", "_amplitude.png", "_points.pcd"}) {
      EXPECT_TRUE(fs::exists(stem + sibling)) << stem + sibling;
    }
  }
  EXPECT_EQ(exr_files, static_cast<int>(written[0]));
  const sim::ExrImage exr = sim::read_exr(first_exr);
  ASSERT_EQ(exr.width, kWidth);
  ASSERT_EQ(exr.height, kHeight);
  const auto& range = exr.channel("range", first_exr);
  EXPECT_FLOAT_EQ(range[10 * kWidth + 5], true_range(5, 10) + range_error(5, 10));
  EXPECT_EQ(exr.attributes.at("tofpipe.sequence"), "0");
}

}  // namespace
}  // namespace tofpipe::testing
