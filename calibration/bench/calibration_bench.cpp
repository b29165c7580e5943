// Throughput of the calibration node's stages on a 320×240 OPT8241-class frame, m = 4, b_0 at a
// low frequency (20 quads): demodulation of one take, outlier-take rejection + averaging of N
// takes, and a full output frame of CalibrationPipeline (N takes, σ = 0.6 px, biasing).
#include <benchmark/benchmark.h>

#include "../tests/synthetic_buckets.hpp"
#include "tofpipe/calibration/calibration_pipeline.hpp"

namespace tofpipe::calibration {
namespace {

constexpr std::uint32_t kW = 320, kH = 240, kM = 4;

struct Fixture {
  std::vector<msgs::QuadSettings> quads = testing::make_plan(kM, 20e6, ZerothMoment::low_frequency);
  testing::SyntheticScene scene{kW, kH};
  std::unique_ptr<msgs::RawFrame> raw = testing::make_raw();
  CalibrationTable table;
  Fixture() {
    scene.random_gains(1);
    for (std::size_t p = 0; p < scene.pixels(); ++p) {
      scene.returns[p] = {{0.5, 20000.0}};
      scene.ambient[p] = 20000.0;
    }
    testing::render(scene, quads, *raw);
    MomentDemodulator d;
    d.prepare(quads, kW, kH);
    std::vector<DemodulatedFrame> takes(1);
    takes[0].allocate(kW, kH, kM);
    d.demodulate(*raw, takes[0]);
    table = CalibrationTable::record(d.plan(), takes, {.calibration_path_m = 0.5});
    for (std::size_t p = 0; p < scene.pixels(); ++p) {
      const double path = 3.0 + 0.00005 * double(p);
      scene.returns[p] = {{path, 12000.0}, {path + 1.5, 5000.0}};
    }
    testing::render(scene, quads, *raw);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_Demodulate(benchmark::State& state) {
  auto& f = fixture();
  MomentDemodulator d;
  d.prepare(f.quads, kW, kH);
  DemodulatedFrame out;
  out.allocate(kW, kH, kM);
  for (auto _ : state) {
    benchmark::DoNotOptimize(d.demodulate(*f.raw, out));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kW * kH);
}
BENCHMARK(BM_Demodulate)->Unit(benchmark::kMillisecond);

void BM_AverageTakes(benchmark::State& state) {
  auto& f = fixture();
  const auto n = std::uint32_t(state.range(0));
  MomentDemodulator d;
  d.prepare(f.quads, kW, kH);
  std::vector<DemodulatedFrame> takes(n);
  for (auto& t : takes) {
    t.allocate(kW, kH, kM);
    d.demodulate(*f.raw, t);
  }
  TakeAverager averager;
  averager.prepare(kW, kH, kM, {});
  DemodulatedFrame mean;
  mean.allocate(kW, kH, kM);
  TakeRejection rejection;
  for (auto _ : state) {
    benchmark::DoNotOptimize(averager.average(takes, mean, rejection));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kW * kH);
}
BENCHMARK(BM_AverageTakes)->Arg(1)->Arg(5)->Arg(20)->Unit(benchmark::kMillisecond);

// One output frame: N pushes (the last one does the averaging, division, smoothing, biasing).
void BM_PipelineFrame(benchmark::State& state) {
  auto& f = fixture();
  CalibrationConfig config;
  config.takes = std::uint32_t(state.range(0));
  config.smoothing_sigma_px = float(state.range(1)) / 10.0f;
  CalibrationPipeline pipeline;
  pipeline.prepare(config, f.table, f.quads, kW, kH);
  auto out = std::make_unique<msgs::MomentFrame>();
  for (auto _ : state) {
    for (std::uint32_t t = 0; t < config.takes; ++t)
      benchmark::DoNotOptimize(pipeline.push(*f.raw, *out));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kW * kH);
}
BENCHMARK(BM_PipelineFrame)
    ->Args({1, 0})
    ->Args({1, 6})
    ->Args({5, 6})
    ->Args({20, 6})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tofpipe::calibration

BENCHMARK_MAIN();
