// Throughput of the calibration node's stages on a 320×240 OPT8241-class frame.
//  * Synthetic (m = 4, b_0 at a low frequency, 20 quads, two noise-free Diracs per pixel: every
//    pixel singular, the biasing worst case): demodulation of one take, outlier-take rejection +
//    averaging of N takes, a full output frame of CalibrationPipeline (N takes, σ = 0.6 px).
//  * Sim (sim/scenes/mirror_wall.yaml through the real simulator, arccos n = 8, b_0 at 0.9 MHz,
//    table recorded from sim/scenes/calibration.yaml with the same camera): the node's real work
//    per output frame, and its steps — smoothing, and biasing (fast_bias against
//    core::bias_batch on the same pixels: those the pipeline hands to the biasing).
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <tuple>

#include "../tests/synthetic_buckets.hpp"
#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/calibration/fast_bias.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/simulator.hpp"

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

// ---- the simulator's mirror wall -------------------------------------------------------------

constexpr std::uint32_t kSimTakes = 4;

struct SimFixture {
  std::vector<std::unique_ptr<msgs::RawFrame>> raws;  // kSimTakes consecutive takes
  CalibrationTable table;
  std::vector<msgs::QuadSettings> quads;

  SimFixture(std::uint32_t m, double frequency_hz) {
    sim::Scene scene = sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/mirror_wall.yaml");
    auto& camera = scene.cameras.at(0);
    camera.width = kW;
    camera.height = kH;
    camera.capture.order = m;
    camera.capture.base_frequency_hz = frequency_hz;
    camera.capture.takes = 1;
    sim::validate_scene(scene);
    // The table as range/src/evaluation.cpp records it (fewer takes: a benchmark, not a test).
    sim::Scene setup = sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/calibration.yaml");
    setup.cameras.at(0) = camera;
    setup.lights.at(0).device = 0;
    setup.render.seed = scene.render.seed;
    sim::validate_scene(setup);
    auto truth = std::make_unique<msgs::GroundTruth>();
    {
      sim::Simulator simulator(setup, {});
      simulator.prepare();
      auto raw = testing::make_raw();
      MomentDemodulator d;
      std::vector<DemodulatedFrame> takes(5);
      for (std::uint32_t t = 0; t < takes.size(); ++t) {
        simulator.frame(1000 + t, *raw, *truth);
        if (t == 0) d.prepare(*raw);
        takes[t].allocate(kW, kH, m);
        d.demodulate(*raw, takes[t]);
      }
      table = CalibrationTable::record(
          d.plan(), takes, {.calibration_path_m = setup.synthetic_returns.at(0).path_length_m});
    }
    sim::Simulator simulator(scene, {});
    simulator.prepare();
    for (std::uint32_t t = 0; t < kSimTakes; ++t) {
      raws.push_back(testing::make_raw());
      simulator.frame(t, *raws.back(), *truth);
    }
    quads.assign(raws[0]->quads.begin(), raws[0]->quads.begin() + raws[0]->quad_count);
  }
};

SimFixture& sim_fixture(std::uint32_t m, double frequency_hz) {
  static std::map<std::pair<std::uint32_t, double>, std::unique_ptr<SimFixture>> fixtures;
  auto& f = fixtures[{m, frequency_hz}];
  if (!f) f = std::make_unique<SimFixture>(m, frequency_hz);
  return *f;
}

// Args: m, base frequency [MHz], takes per output frame, threads. Time per output frame (CPU
// time: the calling thread's only, so with threads > 1 compare the wall time).
void BM_SimFrame(benchmark::State& state) {
  const auto m = std::uint32_t(state.range(0));
  auto& f = sim_fixture(m, double(state.range(1)) * 1e6);
  CalibrationConfig config;
  config.takes = std::uint32_t(state.range(2));
  config.threads = std::uint32_t(state.range(3));
  CalibrationPipeline pipeline;
  pipeline.prepare(config, f.table, f.quads, kW, kH);
  auto out = std::make_unique<msgs::MomentFrame>();
  for (auto _ : state) {
    for (std::uint32_t t = 0; t < config.takes; ++t)
      benchmark::DoNotOptimize(pipeline.push(*f.raws[t % kSimTakes], *out));
    benchmark::ClobberMemory();
  }
  const auto& st = pipeline.last_statistics();
  state.counters["biased_%"] = 100.0 * st.count(core::PixelStatus::biased) / double(kW * kH);
  state.counters["ok_%"] = 100.0 * st.count(core::PixelStatus::ok) / double(kW * kH);
  state.SetItemsProcessed(state.iterations() * kW * kH);
}
BENCHMARK(BM_SimFrame)
    ->Args({3, 23, 1, 1})
    ->Args({3, 23, 4, 1})
    ->Args({4, 16, 1, 1})
    ->Args({4, 16, 4, 1})
    ->Args({3, 23, 1, 2})
    ->Args({4, 16, 1, 2})
    ->Args({3, 23, 4, 2})
    ->Args({4, 16, 4, 2})
    ->Unit(benchmark::kMillisecond);
// The same frames with the CPU time of every thread (the workers' too) against the wall time:
// the total CPU a frame costs in 2 bands against 1 (what banding adds: hand-overs, the row-pass
// planes, caches not shared), and whether the bands' shares are equal (wall ≈ CPU / 2).
BENCHMARK(BM_SimFrame)
    ->Name("BM_SimFrameAllThreads")
    ->Args({3, 23, 1, 1})
    ->Args({3, 23, 1, 2})
    ->Args({4, 16, 1, 1})
    ->Args({4, 16, 1, 2})
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The pixels the pipeline hands to the biasing (status ok after smoothing; m, f as BM_SimFrame,
// one take): the pipeline's output with biasing off.
std::vector<std::array<core::Complex<float>, core::kMaxSize>> bias_input(std::uint32_t m,
                                                                         double frequency_hz) {
  auto& f = sim_fixture(m, frequency_hz);
  CalibrationConfig config;
  config.apply_bias = false;
  CalibrationPipeline pipeline;
  pipeline.prepare(config, f.table, f.quads, kW, kH);
  auto out = std::make_unique<msgs::MomentFrame>();
  pipeline.push(*f.raws[0], *out);
  const std::size_t n = std::size_t(kW) * kH;
  std::vector<std::array<core::Complex<float>, core::kMaxSize>> pixels;
  for (std::size_t p = 0; p < n; ++p) {
    const auto st = core::PixelStatus(out->status[p]);
    if (st != core::PixelStatus::ok && st != core::PixelStatus::invalid_measurement) continue;
    std::array<core::Complex<float>, core::kMaxSize> b{};
    for (std::uint32_t j = 0; j <= m; ++j)
      b[j] = {out->moments_re[j * n + p], out->moments_im[j * n + p]};
    pixels.push_back(b);
  }
  return pixels;
}

// Args: m, base frequency [MHz], 0 = core::bias_batch (before), 1 = fast_bias (after).
void BM_SimBias(benchmark::State& state) {
  const int m = int(state.range(0));
  const auto input = bias_input(std::uint32_t(m), double(state.range(1)) * 1e6);
  auto pixels = input;
  std::vector<core::BiasResult<float>> results(pixels.size());
  std::size_t changed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    pixels = input;
    state.ResumeTiming();
    if (state.range(2) == 0)
      core::bias_batch(m, pixels, float(core::kDefaultRelativeBias), core::BiasMode::raise_b0,
                       results);
    else
      fast_bias(m, pixels, {}, results);
    benchmark::ClobberMemory();
  }
  for (const auto& r : results) changed += r.changed;
  if (state.range(2) == 1) {  // Levinson passes per block of kFastBiasLanes pixels
    double passes = 0, blocks = 0;
    FastBiasBlock block;
    for (std::size_t first = 0; first + kFastBiasLanes <= input.size();
         first += kFastBiasLanes, ++blocks) {
      for (int l = 0; l < kFastBiasLanes; ++l)
        for (int j = 0; j <= m; ++j) {
          block.re[j][l] = input[first + l][j].real();
          block.im[j][l] = input[first + l][j].imag();
        }
      passes += fast_bias_block(m, block, kFastBiasLanes, {}).passes;
    }
    state.counters["passes/block"] = passes / blocks;
  }
  state.counters["pixels"] = double(input.size());
  state.counters["changed_%"] = 100.0 * double(changed) / double(input.size());
  state.SetItemsProcessed(state.iterations() * std::int64_t(input.size()));
}
BENCHMARK(BM_SimBias)
    ->Args({3, 23, 0})
    ->Args({3, 23, 1})
    ->Args({4, 16, 0})
    ->Args({4, 16, 1})
    ->Unit(benchmark::kMillisecond);

// Masked smoothing of the 2m+1 planes of one frame (σ = 0.6 px, every pixel valid).
void BM_Smoothing(benchmark::State& state) {
  const auto m = std::uint32_t(state.range(0));
  const std::size_t n = std::size_t(kW) * kH;
  GaussianSmoother smoother;
  smoother.prepare(kW, kH, 0.6f);
  std::vector<std::uint8_t> valid(n, 1);
  std::vector<float> planes((2 * m + 1) * n);
  for (std::size_t i = 0; i < planes.size(); ++i) planes[i] = float(i % 977);
  for (auto _ : state) {
    smoother.set_mask(valid);
    for (std::uint32_t k = 0; k < 2 * m + 1; ++k) smoother.smooth({planes.data() + k * n, n});
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(n));
}
BENCHMARK(BM_Smoothing)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tofpipe::calibration

BENCHMARK_MAIN();
