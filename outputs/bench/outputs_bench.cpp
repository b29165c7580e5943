// Cost of the outputs at 320×240: the receive-path copy of a RangeFrame into a writer buffer
// (what the file_writer's subscriber pays per written frame), each file writer on the writer
// thread (EXR, the two PNGs with an auto colour range, PCD and PLY at decimation 2), and the
// monitor's per-frame statistics with ground truth.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "../tests/test_frames.hpp"
#include "tofpipe/outputs/colour_png.hpp"
#include "tofpipe/outputs/depth_exr.hpp"
#include "tofpipe/outputs/file_writer.hpp"
#include "tofpipe/outputs/point_cloud_file.hpp"
#include "tofpipe/outputs/range_monitor.hpp"

namespace tofpipe::outputs {
namespace {

namespace fs = std::filesystem;
constexpr std::uint32_t kW = 320, kH = 240;

struct Fixture {
  std::unique_ptr<msgs::RangeFrame> range = testing::make_range(kW, kH, 0, 1000);
  std::unique_ptr<msgs::PointCloud> cloud = testing::make_cloud(kW, kH, 1000);
  OutputFrame frame;
  fs::path dir = fs::temp_directory_path() / "tofpipe_outputs_bench";
  Fixture() {
    fs::create_directories(dir);
    frame.copy_range(*range);
    frame.copy_cloud(*cloud);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_CopyRangeAndCloud(benchmark::State& state) {
  Fixture& f = fixture();
  OutputFrame frame;
  for (auto _ : state) {
    frame.copy_range(*f.range);
    frame.copy_cloud(*f.cloud);
    benchmark::DoNotOptimize(frame.range_m.data());
  }
}
BENCHMARK(BM_CopyRangeAndCloud)->Unit(benchmark::kMillisecond);

void BM_WriteDepthExr(benchmark::State& state) {
  Fixture& f = fixture();
  const std::string path = (f.dir / "bench_depth.exr").string();
  for (auto _ : state) write_depth_exr(path, f.frame, "bench");
}
BENCHMARK(BM_WriteDepthExr)->Unit(benchmark::kMillisecond);

void BM_WriteTwoPngsAutoRange(benchmark::State& state) {
  Fixture& f = fixture();
  std::vector<float> scratch;
  const std::size_t n = f.frame.pixels();
  const std::span<const float> range(f.frame.range_m.data(), n);
  const std::span<const float> amplitude(f.frame.amplitude.data(), n);
  const std::span<const std::uint8_t> usable(f.frame.usable.data(), n);
  for (auto _ : state) {
    write_colour_png((f.dir / "bench_depth.png").string(), range, usable, kW, kH,
                     percentile_range(range, usable, 2.0F, 98.0F, scratch));
    write_colour_png((f.dir / "bench_amplitude.png").string(), amplitude, {}, kW, kH,
                     percentile_range(amplitude, {}, 2.0F, 98.0F, scratch));
  }
}
BENCHMARK(BM_WriteTwoPngsAutoRange)->Unit(benchmark::kMillisecond);

void BM_WritePointCloud(benchmark::State& state) {
  Fixture& f = fixture();
  const auto format = state.range(0) == 0 ? CloudFileFormat::pcd : CloudFileFormat::ply;
  const std::string path = (f.dir / (format == CloudFileFormat::pcd ? "b.pcd" : "b.ply")).string();
  for (auto _ : state) write_point_cloud(path, f.frame, 2, format);
}
BENCHMARK(BM_WritePointCloud)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_MonitorFrameWithTruth(benchmark::State& state) {
  Fixture& f = fixture();
  auto truth = std::make_unique<msgs::GroundTruth>();
  truth->header.stamp_capture_ns = 1000;
  truth->width = kW;
  truth->height = kH;
  for (std::size_t i = 0; i < std::size_t{kW} * kH; ++i) {
    truth->range_m[i] = f.range->range_m[i] + 0.003F;
    truth->direct[i] = 1.0F;
    truth->indirect[i] = (i % 7 == 0) ? 0.2F : 0.0F;
    truth->return_count[i] = 1;
  }
  RangeMonitor monitor(8, 0);
  monitor.on_truth(*truth);
  std::int64_t now = 2000;
  for (auto _ : state) {
    monitor.on_range(*f.range, now);
    now += 1000;
  }
  benchmark::DoNotOptimize(monitor.report(now));
}
BENCHMARK(BM_MonitorFrameWithTruth)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tofpipe::outputs

BENCHMARK_MAIN();
