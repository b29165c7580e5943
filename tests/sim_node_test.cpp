// Multi-process tests of the sim node and `tofpipe sim render` (docs/sim-node.md):
//   * the node publishes RawFrames and GroundTruth of a small wall scene through the real
//     transport: consecutive sequences, the plan's sizes, DN values in range, the wall's range in
//     the ground truth (a plane at 2 m: centre pixels 2 m, every pixel 2 m / cos θ), and the
//     frames a subscriber in another process receives are bit-identical to what a Simulator in
//     this process computes for the same seed and sequence (determinism end to end);
//   * a missing or malformed scene makes the node exit 2 naming the file (and the field);
//   * `tofpipe sim render` writes EXR files that read back into the frames the Simulator makes,
//     plus manifest.json; a bad scene exits 2 with the loader's message.
// The fixture starts RouDi if none runs; the test process itself never registers with RouDi
// (a RouDi owner that registers gets SIGTERMed when it stops RouDi): the subscriber is a forked
// child writing a report file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "process_helpers.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/exr_image.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/simulator.hpp"
#include "tofpipe/sim/transient_cube.hpp"
#include "tofpipe/transport/roudi.hpp"
#include "tofpipe/transport/transport.hpp"

namespace tofpipe::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr double kWallM = 2.0;
constexpr std::uint32_t kWidth = 64, kHeight = 48;

/// A 64×48 camera (60° field of view) facing a large Lambertian wall 2 m away, colocated light.
std::string wall_scene_yaml(const std::string& camera_name) {
  return "name: node_test_wall\n"
         "description: A wall 2 m in front of a 64x48 camera (sim_node_test).\n"
         "duration_s: 0\n"
         "cameras:\n"
         "  - name: " +
         camera_name +
         "\n"
         "    width: 64\n"
         "    height: 48\n"
         "    intrinsics: {fov_deg: 60}\n"
         "    pose: {position: [0, 0, 0], look_at: [2, 0, 0], up: [0, 0, 1]}\n"
         "    capture: {base_frequency_hz: 20.0e6, order: 2, exposure_s: 1.0e-3, "
         "frame_rate_hz: 30}\n"
         "lights:\n"
         "  - {name: laser, device: " +
         camera_name +
         ", colocated: true, power: 8}\n"
         "materials:\n"
         "  - {name: wall, kind: lambertian, albedo: 0.8}\n"
         "objects:\n"
         "  - name: wall\n"
         "    shape: rectangle\n"
         "    material: wall\n"
         "    pose: {position: [2, 0, 0], normal: [-1, 0, 0], up: [0, 0, 1]}\n"
         "    size: [10, 10]\n"
         "render: {max_bounces: 0, seed: 3}\n";
}

std::uint64_t fnv1a(const void* data, std::size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ULL;
  return h;
}

std::string node_binary() {
  return std::string(TOFPIPE_BINARY_DIR) + "/bin/tofpipe_node_sim";
}

class SimNode : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    transport::RoudiOptions options;
    options.ready_timeout = 20s;  // RouDi reserves ~0.9 GB first: 5 s is too short under load 10+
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
    dir_ = fs::temp_directory_path() /
           ("tofpipe_sim_node_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // A camera name of this run only, so its topics do not mix with another run's.
    camera_ = "it" + std::to_string(::getpid());
    scene_path_ = (dir_ / "wall.yaml").string();
    std::ofstream(scene_path_) << wall_scene_yaml(camera_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static transport::RoudiProcess* roudi_;
  fs::path dir_;
  std::string camera_;
  std::string scene_path_;
};
transport::RoudiProcess* SimNode::roudi_ = nullptr;

/// The forked subscriber: takes `want` raw frames and ground truths (or gives up after 20 s) and
/// writes one line per sample to `report`, then "done". Never returns.
[[noreturn]] void subscriber_child(const std::string& camera, const std::string& report, int want,
                                   const msgs::CapturePlan* good_plan = nullptr,
                                   const msgs::CapturePlan* bad_plan = nullptr,
                                   const std::string& plan_topic = {}) {
  std::FILE* out = std::fopen(report.c_str(), "w");
  if (out == nullptr) ::_exit(10);
  transport::InitOptions init;
  init.app_name = "sim_node_test_sub_" + std::to_string(::getpid());
  if (!transport::init(init)) {
    std::fprintf(out, "init failed\n");
    std::fclose(out);
    ::_exit(11);
  }
  auto raw_sub = transport::Subscriber<msgs::RawFrame>::create("/tofpipe/" + camera + "/raw",
                                                               {.queue_capacity = 4});
  auto truth_sub = transport::Subscriber<msgs::GroundTruth>::create(
      "/tofpipe/" + camera + "/ground_truth", {.queue_capacity = 2});
  if (!raw_sub || !truth_sub) {
    std::fprintf(out, "subscribe failed\n");
    std::fclose(out);
    ::_exit(12);
  }
  std::optional<transport::Publisher<msgs::CapturePlan>> plan_pub;
  if (good_plan != nullptr) {
    auto pub = transport::Publisher<msgs::CapturePlan>::create(plan_topic, {.history_capacity = 1});
    if (!pub) ::_exit(13);
    plan_pub.emplace(std::move(pub).value());
    auto loan = plan_pub->loan();
    if (!loan) ::_exit(14);
    *loan.value() = *good_plan;
    plan_pub->publish(std::move(loan.value()));
  }
  std::fprintf(out, "ready\n");
  std::fflush(out);
  int raws = 0, truths = 0;
  bool bad_sent = false;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while ((raws < want || truths < want) && std::chrono::steady_clock::now() < deadline) {
    raw_sub.value().wait_for_data(20ms);
    while (raws < want) {
      auto s = raw_sub.value().take();
      if (!s) break;
      const msgs::RawFrame& r = *s.value();
      const std::size_t pixels = std::size_t(r.width) * r.height;
      const std::size_t n = std::min<std::size_t>(r.quad_count * pixels, r.quad_images.size());
      std::uint32_t lo = 65535, hi = 0;
      double sum = 0;
      for (std::size_t i = 0; i < n; ++i) {
        lo = std::min<std::uint32_t>(lo, r.quad_images[i]);
        hi = std::max<std::uint32_t>(hi, r.quad_images[i]);
        sum += r.quad_images[i];
      }
      std::fprintf(out, "plan %llu %u %.1f\n", static_cast<unsigned long long>(r.header.sequence),
                   r.header.capture_plan_id, r.quads[4].light_frequency_hz);
      std::fprintf(out, "raw %llu %u %u %u %u %u %u %.3f %llu %llu %s\n",
                   static_cast<unsigned long long>(r.header.sequence), r.width, r.height,
                   r.quad_count, r.saturation_level, lo, hi, n > 0 ? sum / n : 0.0,
                   static_cast<unsigned long long>(fnv1a(r.quad_images.data(), n * 2)),
                   static_cast<unsigned long long>(r.header.stamp_capture_ns),
                   std::string(msgs::get_string(r.header.frame_id)).c_str());
      ++raws;
      if (plan_pub && bad_plan != nullptr && raws == want / 2 && !bad_sent) {
        auto loan = plan_pub->loan();
        if (loan) {
          *loan.value() = *bad_plan;
          plan_pub->publish(std::move(loan.value()));
          bad_sent = true;
        }
      }
    }
    while (truths < want) {
      auto s = truth_sub.value().take();
      if (!s) break;
      const msgs::GroundTruth& g = *s.value();
      const std::size_t pixels = std::size_t(g.width) * g.height;
      const std::size_t centre = (g.height / 2) * g.width + g.width / 2;
      double direct = 0, range_min = 1e9, range_max = 0;
      unsigned ones = 0;
      for (std::size_t p = 0; p < pixels; ++p) {
        direct += g.direct[p];
        range_min = std::min<double>(range_min, g.range_m[p]);
        range_max = std::max<double>(range_max, g.range_m[p]);
        ones += g.return_count[p] == 1 ? 1U : 0U;
      }
      std::fprintf(out, "truth %llu %u %u %.6f %.6f %.6f %.6f %u %u\n",
                   static_cast<unsigned long long>(g.header.sequence), g.width, g.height,
                   g.range_m[centre], range_min, range_max, direct / pixels, ones,
                   g.return_count_max);
      ++truths;
    }
    std::fflush(out);
  }
  std::fprintf(out, "done %d %d\n", raws, truths);
  std::fclose(out);
  ::_exit(0);
}

bool file_contains(const std::string& path, const std::string& needle) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str().find(needle) != std::string::npos;
}

TEST_F(SimNode, PublishesPlausibleDeterministicFramesAndGroundTruth) {
  const std::string report = (dir_ / "sub.txt").string();
  const int want = 8;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) subscriber_child(camera_, report, want);
  // Wait until the subscriber is connected, then run the node for 30 frames at 20 Hz.
  for (int i = 0; i < 500 && !file_contains(report, "ready"); ++i)
    std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(file_contains(report, "ready")) << "subscriber did not start";
  const auto run =
      launcher::run_and_capture({node_binary(), "--name", "sim_test", "-p", "scene:=" + scene_path_,
                                 "-p", "rate:=20", "-p", "frames:=30", "-p", "seed:=11", "-p",
                                 "plan_topic:=/it" + std::to_string(::getpid()) + "/plan"},
                                {}, 60s);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_EQ(run.exit_code, runtime::kExitOk) << run.output;
  EXPECT_NE(run.output.find("published 30 frames (0 dropped for lack of loans): done"),
            std::string::npos)
      << run.output;

  // The frames this process computes for seed 11 (the node's seed parameter).
  sim::Scene scene = sim::load_scene(scene_path_);
  scene.render.seed = 11;
  sim::Simulator reference(scene, {});
  reference.prepare();
  auto raw = std::make_unique<msgs::RawFrame>();
  auto truth = std::make_unique<msgs::GroundTruth>();

  std::ifstream in(report);
  std::string kind;
  long long last_raw = -1;
  int raws = 0, truths = 0;
  const double half_fov = 30.0 * 3.14159265358979 / 180.0;
  const double corner_tan = std::hypot(std::tan(half_fov), std::tan(half_fov) * kHeight / kWidth);
  const double max_range = kWallM * std::sqrt(1.0 + corner_tan * corner_tan);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    fields >> kind;
    if (kind == "raw") {
      unsigned long long seq = 0, hash = 0, stamp = 0;
      unsigned w = 0, h = 0, quads = 0, sat = 0, lo = 0, hi = 0;
      double mean = 0;
      std::string frame_id;
      fields >> seq >> w >> h >> quads >> sat >> lo >> hi >> mean >> hash >> stamp >> frame_id;
      EXPECT_EQ(w, kWidth);
      EXPECT_EQ(h, kHeight);
      EXPECT_EQ(quads, 4U + 2U * 4U);  // b_0 at 900 kHz + harmonics 1, 2
      EXPECT_EQ(sat, 4095U);
      EXPECT_LE(hi, sat);
      EXPECT_GT(mean, 64.0 + 20.0) << "the lit wall reads above the black level";
      EXPECT_GT(stamp, 0U);
      EXPECT_EQ(frame_id, camera_ + "_optical");
      if (last_raw >= 0) {
        EXPECT_EQ(static_cast<long long>(seq), last_raw + 1) << "sequence gap";
      }
      last_raw = static_cast<long long>(seq);
      reference.frame(seq, *raw, *truth);
      const std::size_t n = std::size_t(raw->quad_count) * raw->width * raw->height;
      EXPECT_EQ(hash, fnv1a(raw->quad_images.data(), n * 2))
          << "frame " << seq << " differs from this process's Simulator with the same seed";
      ++raws;
    } else if (kind == "truth") {
      unsigned long long seq = 0;
      unsigned w = 0, h = 0, ones = 0, max_returns = 0;
      double centre = 0, range_min = 0, range_max = 0, direct_mean = 0;
      fields >> seq >> w >> h >> centre >> range_min >> range_max >> direct_mean >> ones >>
          max_returns;
      EXPECT_EQ(w, kWidth);
      EXPECT_NEAR(centre, kWallM, 2e-3 * kWallM) << "centre pixel sees the wall at 2 m";
      EXPECT_GE(range_min, kWallM * (1 - 1e-4));
      EXPECT_LE(range_max, max_range * (1 + 1e-3));
      EXPECT_GT(range_max, kWallM * 1.1) << "corners are farther";
      EXPECT_GT(direct_mean, 0.0);
      EXPECT_EQ(ones, kWidth * kHeight) << "one return per pixel";
      EXPECT_EQ(max_returns, 1U);
      ++truths;
    }
  }
  EXPECT_EQ(raws, want) << run.output;
  EXPECT_EQ(truths, want) << run.output;
}

TEST_F(SimNode, FollowsACapturePlanFromTheTopicAndIgnoresABadOne) {
  // A plan with harmonic 1 at 30 MHz (plan id 5), published (history 1) before the node starts,
  // then a plan breaking the 80 MHz light limit (plan id 6) halfway.
  const sim::Scene scene = sim::load_scene(scene_path_);
  auto good = std::make_unique<msgs::CapturePlan>();
  sim::make_default_plan(scene, *good, 5);
  for (std::uint32_t q = 4; q < 8; ++q) {
    sim::plan_quad(*good, 0, 0, q).light_frequency_hz = 30e6;
    sim::plan_quad(*good, 0, 0, q).sensor_frequency_hz = 30e6;
  }
  auto bad = std::make_unique<msgs::CapturePlan>(*good);
  bad->plan_id = 6;
  sim::plan_quad(*bad, 0, 0, 4).light_frequency_hz = 200e6;
  const std::string plan_topic = "/it" + std::to_string(::getpid()) + "/plan";
  const std::string report = (dir_ / "sub.txt").string();
  const int want = 16;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) subscriber_child(camera_, report, want, good.get(), bad.get(), plan_topic);
  for (int i = 0; i < 500 && !file_contains(report, "ready"); ++i)
    std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(file_contains(report, "ready")) << "subscriber did not start";
  const auto run = launcher::run_and_capture(
      {node_binary(), "--name", "sim_plan_test", "-p", "scene:=" + scene_path_, "-p", "rate:=20",
       "-p", "frames:=40", "-p", "plan_topic:=" + plan_topic},
      {}, 60s);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_EQ(run.exit_code, runtime::kExitOk) << run.output;
  const auto applied = numbers_between(
      run.output, "capture plan 5 (revision 0) from " + plan_topic + ": applied from frame ", "\n");
  ASSERT_EQ(applied.size(), 1U) << run.output;
  EXPECT_NE(
      run.output.find("capture plan 6 rejected: quads[device 0 ('" + camera_ +
                      "'), frame 0, quad 4]: light_frequency_hz 2e+08 Hz above the light limit"),
      std::string::npos)
      << run.output;
  std::ifstream in(report);
  std::string kind;
  int plans = 0, on_new_plan = 0;
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    fields >> kind;
    if (kind != "plan") continue;
    unsigned long long seq = 0;
    unsigned plan_id = 0;
    double f1 = 0;
    fields >> seq >> plan_id >> f1;
    ++plans;
    if (seq >= applied[0]) {
      EXPECT_EQ(plan_id, 5U) << "frame " << seq;
      EXPECT_EQ(f1, 30e6) << "frame " << seq;
      ++on_new_plan;
    } else {
      EXPECT_EQ(plan_id, 1U) << "frame " << seq;
      EXPECT_EQ(f1, 20e6) << "frame " << seq;
    }
  }
  EXPECT_EQ(plans, want);
  EXPECT_GE(on_new_plan, want - 3) << "the plan applies within the frames already in flight";
}

TEST_F(SimNode, AMissingOrBrokenSceneExitsTwoNamingTheFile) {
  const std::string missing = (dir_ / "no_such_scene.yaml").string();
  auto run = launcher::run_and_capture({node_binary(), "-p", "scene:=" + missing}, {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find(missing), std::string::npos) << run.output;

  const std::string broken = (dir_ / "broken.yaml").string();
  std::string text = wall_scene_yaml(camera_);
  text.replace(text.find("albedo: 0.8"), 11, "albedo: 1.7");
  std::ofstream(broken) << text;
  run = launcher::run_and_capture({node_binary(), "-p", "scene:=" + broken}, {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find(broken), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("albedo"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("1.7"), std::string::npos) << run.output;
  // Exit 2 (usage), not 3 (transport): the scene is validated before the node touches RouDi.

  run = launcher::run_and_capture(
      {node_binary(), "-p", "scene:=" + scene_path_, "-p", "camera:=nosuch"}, {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("no camera 'nosuch'"), std::string::npos) << run.output;

  // The launch file's plan parameters go through the same validation: 5 MHz is below the
  // camera's 12 MHz light limit.
  run = launcher::run_and_capture({node_binary(), "-p", "scene:=" + scene_path_, "-p",
                                   "base_frequency_hz:=5e6", "-p", "order:=1"},
                                  {}, 20s);
  EXPECT_EQ(run.exit_code, runtime::kExitUsageError) << run.output;
  EXPECT_NE(run.output.find("cameras[0].capture.base_frequency_hz"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("5000000"), std::string::npos) << run.output;
}

TEST_F(SimNode, RenderCommandWritesFramesThatReadBackIntoTheSimulatorsFrames) {
  const fs::path out = dir_ / "render";
  const auto run = run_tofpipe({"sim", "render", scene_path_, "--out", out.string(), "--frames",
                                "3", "--seed", "4", "--transient", "--no-progress"},
                               60s);
  ASSERT_EQ(run.exit_code, runtime::kExitOk) << run.output;
  for (const char* name : {"manifest.json", "frame_000000_raw.exr", "frame_000000_raw.json",
                           "frame_000002_truth.exr", "transient.exr"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  EXPECT_TRUE(file_contains((out / "manifest.json").string(), "\"frame_000002_raw.exr\""));
  EXPECT_TRUE(file_contains((out / "manifest.json").string(), "\"seed\": 4"));
  EXPECT_TRUE(file_contains((out / "frame_000001_raw.json").string(), "\"light_frequency_hz\""));

  sim::Scene scene = sim::load_scene(scene_path_);
  scene.render.seed = 4;
  sim::Simulator reference(scene, {});
  reference.prepare();
  auto expected = std::make_unique<msgs::RawFrame>();
  auto expected_truth = std::make_unique<msgs::GroundTruth>();
  auto read = std::make_unique<msgs::RawFrame>();
  auto read_truth = std::make_unique<msgs::GroundTruth>();
  for (std::uint64_t i = 0; i < 3; ++i) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "frame_%06llu", static_cast<unsigned long long>(i));
    sim::read_raw_frame_exr((out / (std::string(stem) + "_raw.exr")).string(), *read);
    sim::read_ground_truth_exr((out / (std::string(stem) + "_truth.exr")).string(), *read_truth);
    reference.frame(
        i, *expected, *expected_truth,
        static_cast<std::uint64_t>(static_cast<double>(i) * reference.frame_period_s() * 1e9));
    const std::size_t pixels = std::size_t(kWidth) * kHeight;
    ASSERT_EQ(read->quad_count, expected->quad_count);
    EXPECT_EQ(read->header.sequence, i);
    EXPECT_EQ(std::memcmp(read->quad_images.data(), expected->quad_images.data(),
                          read->quad_count * pixels * 2),
              0)
        << "frame " << i;
    EXPECT_EQ(std::memcmp(read->quads.data(), expected->quads.data(),
                          read->quad_count * sizeof(msgs::QuadSettings)),
              0);
    EXPECT_EQ(std::memcmp(read_truth->range_m.data(), expected_truth->range_m.data(), pixels * 4),
              0);
    EXPECT_EQ(std::memcmp(read_truth->direct.data(), expected_truth->direct.data(), pixels * 4), 0);
  }
  // The transient cube (one channel per path-length bin): the centre pixel's mass times the
  // ground-truth gain is its direct component, all in the bin of path 2 × 2 m.
  const sim::TransientCube cube =
      sim::read_transient_cube((out / "transient.exr").string(), sim::CubeFormat::exr);
  ASSERT_EQ(cube.width, kWidth);
  ASSERT_EQ(cube.height, kHeight);
  std::ifstream manifest_file(out / "manifest.json");
  std::stringstream manifest;
  manifest << manifest_file.rdbuf();
  const auto start_at = manifest.str().find("\"start_m\": ");
  const auto width_at = manifest.str().find("\"bin_width_m\": ");
  ASSERT_NE(start_at, std::string::npos);
  ASSERT_NE(width_at, std::string::npos);
  const double start_m = std::stod(manifest.str().substr(start_at + 11));
  const double bin_m = std::stod(manifest.str().substr(width_at + 15));
  const std::size_t centre = (kHeight / 2) * kWidth + kWidth / 2;
  double mass = 0;
  std::uint32_t peak = 0;
  for (std::uint32_t t = 0; t < cube.bins; ++t) {
    const float v = cube.values[centre * cube.bins + t];
    mass += v;
    if (v > cube.values[centre * cube.bins + peak]) peak = t;
  }
  EXPECT_NEAR(mass * reference.zeroth_moment_gain(), expected_truth->direct[centre],
              1e-4 * expected_truth->direct[centre]);
  EXPECT_EQ(peak, static_cast<std::uint32_t>(
                      std::floor((2.0 * expected_truth->range_m[centre] - start_m) / bin_m)));

  const auto bad =
      run_tofpipe({"sim", "render", (dir_ / "nope.yaml").string(), "--out", out.string()});
  EXPECT_EQ(bad.exit_code, runtime::kExitUsageError) << bad.output;
  EXPECT_NE(bad.output.find("nope.yaml"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace tofpipe::testing
