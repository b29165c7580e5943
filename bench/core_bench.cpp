// Throughput of the numeric core, single-threaded, float (issue "Core numerics", Benchmarks).
//
//   * BM_Batch/<method>/<m>: pixels/s through BatchSolver::run on a pre-generated tile of
//     realistic moments (1–3 sparse returns + a uniform part + Gaussian noise, SNR ≈ 100:1).
//     Counters: px_per_s, ns_per_px, x_naive (cost relative to the naive phase measured in the
//     same process run, on the same m).
//     BM_Batch/mese runs tiles of BatchSolver::kMeseTilePixels through the SIMD batch pair,
//     BM_Batch/pisarenko runs tiles through pisarenko_fast_batch (both incl. the solver's bias /
//     no-signal logic and output writes).
//   * BM_MeseBatchPair/<m>: mese_prepare_batch (with the B − εb₀I test) + mese_range_fast_batch
//     alone, in tiles of kMeseTilePixels like the solver, on the raw (unbiased) moments, px/s.
//   * BM_ChristoffelBatch/<m>: christoffel_mass_batch at one phase per pixel (the MESE direct
//     component, christoffel.hpp), in tiles of kMeseTilePixels like the solver, px/s.
//   * BM_PisarenkoRangeFast/<m>: pisarenko_range_fast per pixel (AoS moments), px/s.
//   * BM_FourBucketNaive: raw quads → moment → naive range (the cheapest possible decoder).
//   * BM_MeseDensity/<m>/<N>: MESE dense density evaluation, samples/s (B's MeseFrameEvaluator).
//   * BM_DopplerPair: 0°/90° heterodyne/homodyne pairs → velocity, pixels/s.
// Targets per core (float): MESE first-peak range m=4 ≥ 5·10⁶ px/s; Pisarenko range m=3 ≥
// 10·10⁶ px/s; density evaluation m=8 ≥ 1·10⁹ samples/s.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

#include "tofpipe/core/baselines.hpp"
#include "tofpipe/core/batch.hpp"
#include "tofpipe/core/christoffel.hpp"
#include "tofpipe/core/doppler.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/mese_range.hpp"
#include "tofpipe/core/pisarenko_fast.hpp"

namespace tofpipe::core {
namespace {

constexpr std::size_t kTilePixels = 4096;  // a few rows of VGA; fits in L2 as SoA
constexpr double kBaseFrequency = 23e6;    // seed 000, most experiments

struct Tile {
  int m = 0;
  std::array<std::vector<float>, kMaxSize> re, im;
  MomentSpans spans() const {
    MomentSpans s;
    for (int j = 0; j <= m; ++j) {
      s.re[j] = re[j];
      s.im[j] = im[j];
    }
    return s;
  }
};

// Sparse + uniform responses with noise, generated once outside the timed loops.
const Tile& realistic_tile(int m) {
  static std::map<int, Tile> tiles;
  auto [it, inserted] = tiles.try_emplace(m);
  Tile& tile = it->second;
  if (!inserted) return tile;
  tile.m = m;
  std::mt19937 rng(1234 + m);
  std::uniform_real_distribution<double> phase(0.3, 5.0), weight(0.3, 1.0), uniform(0.0, 0.4);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int j = 0; j <= m; ++j) {
    tile.re[j].resize(kTilePixels);
    tile.im[j].resize(kTilePixels);
  }
  for (std::size_t p = 0; p < kTilePixels; ++p) {
    std::array<Complex<double>, kMaxSize> b{};
    const int returns = 1 + int(p % 3);
    for (int k = 0; k < returns; ++k) {
      const double w = weight(rng) / (k + 1), phi = phase(rng);
      for (int j = 0; j <= m; ++j) b[j] += std::polar(w, j * phi);
    }
    b[0] += uniform(rng);
    for (int j = 0; j <= m; ++j) {
      tile.re[j][p] = float(b[j].real() + noise(rng));
      tile.im[j][p] = j == 0 ? 0.0f : float(b[j].imag() + noise(rng));
    }
  }
  return tile;
}

struct Outputs {
  std::vector<float> range, amplitude, direct, indirect, confidence;
  std::vector<std::uint8_t> returns, status;
  Outputs()
      : range(kTilePixels),
        amplitude(kTilePixels),
        direct(kTilePixels),
        indirect(kTilePixels),
        confidence(kTilePixels),
        returns(kTilePixels),
        status(kTilePixels) {}
  BatchOutputs spans() { return {range, amplitude, direct, indirect, returns, confidence, status}; }
};

BatchParams params_for(Method method, int m) {
  BatchParams p;
  p.method = method;
  p.m = m;
  p.base_frequency_hz = kBaseFrequency;
  return p;
}

// CPU time of this thread [s]: the 2-core machine is shared, so wall time would charge other
// processes' load to the method being measured (Google Benchmark's rates are CPU time too).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// CPU ns per pixel of a solver on a tile, by a simple loop of at least `seconds`.
double measure_ns_per_pixel(const BatchSolver& solver, const Tile& tile, double seconds) {
  Outputs out;
  const MomentSpans spans = tile.spans();
  const BatchOutputs o = out.spans();
  std::size_t pixels = 0;
  const double start = thread_cpu_seconds();
  double elapsed = 0;
  do {
    solver.run(spans, o);
    benchmark::DoNotOptimize(out.range.data());
    pixels += kTilePixels;
    elapsed = thread_cpu_seconds() - start;
  } while (elapsed < seconds);
  return elapsed * 1e9 / double(pixels);
}

// The naive phase cost per m, measured once per process run (the x_naive denominator).
double naive_ns_per_pixel(int m) {
  static std::map<int, double> cache;
  auto it = cache.find(m);
  if (it != cache.end()) return it->second;
  const BatchSolver naive(params_for(Method::naive, m));
  // Best of three short runs: the first one also pays for warming caches and clocks.
  double ns = measure_ns_per_pixel(naive, realistic_tile(m), 0.1);
  for (int run = 0; run < 2; ++run)
    ns = std::min(ns, measure_ns_per_pixel(naive, realistic_tile(m), 0.1));
  cache[m] = ns;
  return ns;
}

void BM_Batch(benchmark::State& state, Method method, bool confidence) {
  const int m = static_cast<int>(state.range(0));
  BatchSolver solver;
  try {
    BatchParams params = params_for(method, m);
    params.noise_sigma = 0.01;  // the tile's noise per component (two_frequency, adaptive)
    params.compute_confidence = confidence;
    solver.prepare(params);
  } catch (const std::invalid_argument& e) {
    state.SkipWithError(e.what());
    return;
  }
  const Tile& tile = realistic_tile(m);
  const double naive_ns = naive_ns_per_pixel(m);
  Outputs out;
  const MomentSpans spans = tile.spans();
  const BatchOutputs o = out.spans();
  const double start = thread_cpu_seconds();
  for (auto _ : state) {
    solver.run(spans, o);
    benchmark::DoNotOptimize(out.range.data());
    benchmark::ClobberMemory();
  }
  const double seconds = thread_cpu_seconds() - start;
  const double pixels = double(state.iterations()) * kTilePixels;
  state.SetItemsProcessed(static_cast<std::int64_t>(pixels));
  state.counters["px_per_s"] = benchmark::Counter(pixels, benchmark::Counter::kIsRate);
  state.counters["ns_per_px"] =
      benchmark::Counter(pixels, benchmark::Counter::kIsRate | benchmark::Counter::kInvert,
                         benchmark::Counter::OneK::kIs1000);
  // Cost relative to the naive phase on the same m, both measured in this process run.
  state.counters["x_naive"] = seconds * 1e9 / pixels / naive_ns;
  state.counters["naive_ns_per_px"] = naive_ns;
}

/// The SoA spans of pixels [start, start + count) of `tile`, harmonics 0..m (as the solver's
/// 128-pixel tiles).
void tile_spans(const Tile& tile, int m, std::size_t start, std::size_t count,
                std::array<std::span<const float>, kMaxSize>& re,
                std::array<std::span<const float>, kMaxSize>& im) {
  for (int j = 0; j <= m; ++j) {
    re[j] = std::span<const float>(tile.re[j]).subspan(start, count);
    im[j] = std::span<const float>(tile.im[j]).subspan(start, count);
  }
}

void BM_MeseBatchPair(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  constexpr std::size_t kTile = BatchSolver::kMeseTilePixels;
  const Tile& tile = realistic_tile(m);
  const MeseRangeOptions options{.relative_threshold = 0.1, .base_frequency_hz = kBaseFrequency};
  std::vector<MeseModel<float>> models(kTile);
  std::vector<MeseRange<float>> ranges(kTile);
  std::vector<std::uint8_t> shifted_positive(kTile);
  const float relative_bias = float(kDefaultRelativeBias);
  for (auto _ : state) {
    for (std::size_t start = 0; start < kTilePixels; start += kTile) {
      std::array<std::span<const float>, kMaxSize> re{}, im{};
      tile_spans(tile, m, start, kTile, re, im);
      mese_prepare_batch(m, re, im, relative_bias, shifted_positive, models);
      mese_range_fast_batch(models, options, ranges);
      benchmark::DoNotOptimize(ranges.data());
      benchmark::ClobberMemory();
    }
  }
  const double pixels = double(state.iterations()) * kTilePixels;
  state.SetItemsProcessed(static_cast<std::int64_t>(pixels));
  state.counters["px_per_s"] = benchmark::Counter(pixels, benchmark::Counter::kIsRate);
}

void BM_ChristoffelBatch(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  constexpr std::size_t kTile = BatchSolver::kMeseTilePixels;
  const Tile& tile = realistic_tile(m);
  std::vector<float> phase(kTilePixels), mass(kTile);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> angle(0.0f, 6.28f);
  for (float& v : phase) v = angle(rng);
  const std::vector<std::uint8_t> want(kTile, 1);
  for (auto _ : state) {
    for (std::size_t start = 0; start < kTilePixels; start += kTile) {
      std::array<std::span<const float>, kMaxSize> re{}, im{};
      tile_spans(tile, m, start, kTile, re, im);
      const std::span<const float> phases[] = {std::span<const float>(phase).subspan(start, kTile)};
      const std::span<const std::uint8_t> wants[] = {want};
      const std::span<float> masses[] = {mass};
      christoffel_mass_batch(m, re, im, phases, wants, masses);
      benchmark::DoNotOptimize(mass.data());
      benchmark::ClobberMemory();
    }
  }
  const double pixels = double(state.iterations()) * kTilePixels;
  state.SetItemsProcessed(static_cast<std::int64_t>(pixels));
  state.counters["px_per_s"] = benchmark::Counter(pixels, benchmark::Counter::kIsRate);
}

void BM_PisarenkoRangeFast(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Tile& tile = realistic_tile(m);
  std::vector<std::array<Complex<float>, kMaxSize>> pixels(kTilePixels);
  for (std::size_t p = 0; p < kTilePixels; ++p)
    for (int j = 0; j <= m; ++j) pixels[p][j] = {tile.re[j][p], tile.im[j][p]};
  const PisarenkoRangeOptions options{.relative_threshold = 0.1,
                                      .base_frequency_hz = kBaseFrequency};
  const PisarenkoOptions<float> estimator = pisarenko_fast_default_options();
  std::vector<float> range(kTilePixels);
  for (auto _ : state) {
    for (std::size_t p = 0; p < kTilePixels; ++p)
      range[p] = pisarenko_range_fast(std::span<const Complex<float>>(pixels[p].data(), m + 1),
                                      options, estimator)
                     .range_m;
    benchmark::DoNotOptimize(range.data());
    benchmark::ClobberMemory();
  }
  const double pixels_done = double(state.iterations()) * kTilePixels;
  state.SetItemsProcessed(static_cast<std::int64_t>(pixels_done));
  state.counters["px_per_s"] = benchmark::Counter(pixels_done, benchmark::Counter::kIsRate);
}

void BM_FourBucketNaive(benchmark::State& state) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1000.0f);
  std::vector<FourBuckets<float>> quads(kTilePixels);
  for (auto& q : quads) q = {u(rng), u(rng), u(rng), u(rng)};
  std::vector<float> range(kTilePixels);
  for (auto _ : state) {
    for (std::size_t p = 0; p < kTilePixels; ++p)
      range[p] = naive_range(quads[p], kBaseFrequency, 0.0f).range;
    benchmark::DoNotOptimize(range.data());
    benchmark::ClobberMemory();
  }
  const double pixels = double(state.iterations()) * kTilePixels;
  state.SetItemsProcessed(static_cast<std::int64_t>(pixels));
  state.counters["px_per_s"] = benchmark::Counter(pixels, benchmark::Counter::kIsRate);
}

void BM_MeseDensity(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const int samples = static_cast<int>(state.range(1));
  constexpr std::size_t kPixels = 256;
  const Tile& tile = realistic_tile(m);
  std::vector<MeseModel<float>> models;
  std::array<Complex<float>, kMaxSize> b{};
  for (std::size_t p = 0; models.size() < kPixels && p < kTilePixels; ++p) {
    for (int j = 0; j <= m; ++j) b[j] = {tile.re[j][p], tile.im[j][p]};
    auto bs = std::span<Complex<float>>(b.data(), m + 1);
    bias<float>(bs);  // Sec. 6: λ_min ≥ 4·10⁻³ b₀ so that Eq. 2 applies
    const auto model = mese_prepare<float>(bs);
    if (model.status == PixelStatus::ok || model.status == PixelStatus::biased)
      models.push_back(model);
  }
  const MeseFrameEvaluator<float> evaluator(samples);
  std::vector<float> densities(models.size() * std::size_t(samples));
  for (auto _ : state) {
    evaluator.evaluate_batch(models, densities);
    benchmark::DoNotOptimize(densities.data());
    benchmark::ClobberMemory();
  }
  const double total = double(state.iterations()) * double(densities.size());
  state.counters["samples_per_s"] = benchmark::Counter(total, benchmark::Counter::kIsRate);
  state.counters["pixels"] = double(models.size());
}

void BM_DopplerPair(benchmark::State& state) {
  const DopplerEstimator estimator(
      {.illumination_frequency_hz = 30e6, .exposure_s = 1.97e-3, .offset_cycles = 1});
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> h0(kTilePixels), e0(kTilePixels), h90(kTilePixels), e90(kTilePixels),
      v(kTilePixels), s(kTilePixels);
  std::vector<std::uint8_t> st(kTilePixels);
  for (std::size_t p = 0; p < kTilePixels; ++p) {
    e0[p] = u(rng);
    e90[p] = u(rng);
    h0[p] = 0.03f * u(rng);
    h90[p] = 0.03f * u(rng);
  }
  for (auto _ : state) {
    estimator.estimate_pair_batch(h0, e0, h90, e90, v, s, st);
    benchmark::DoNotOptimize(v.data());
    benchmark::ClobberMemory();
  }
  const double pixels = double(state.iterations()) * kTilePixels;
  state.counters["px_per_s"] = benchmark::Counter(pixels, benchmark::Counter::kIsRate);
}

void register_all() {
  const std::pair<const char*, Method> methods[] = {
      {"naive", Method::naive},         {"two_frequency", Method::two_frequency},
      {"two_dirac", Method::two_dirac}, {"mese", Method::mese},
      {"pisarenko", Method::pisarenko}, {"adaptive", Method::adaptive}};
  for (const auto& [name, method] : methods) {
    auto* b = benchmark::RegisterBenchmark(
        (std::string("BM_Batch/") + name).c_str(),
        [method = method](benchmark::State& st) { BM_Batch(st, method, false); });
    for (int m : {3, 4, 8}) b->Arg(m);
  }
  // With the Sec. 5.2 confidence (bounds on the smoothed density at the range) per pixel.
  for (const auto& [name, method] : {methods[3], methods[4]}) {
    benchmark::RegisterBenchmark(
        (std::string("BM_BatchWithConfidence/") + name).c_str(),
        [method = method](benchmark::State& st) { BM_Batch(st, method, true); })
        ->Arg(3)
        ->Arg(4);
  }
  benchmark::RegisterBenchmark("BM_MeseBatchPair", BM_MeseBatchPair)->Arg(3)->Arg(4)->Arg(8);
  benchmark::RegisterBenchmark("BM_ChristoffelBatch", BM_ChristoffelBatch)->Arg(3)->Arg(4)->Arg(8);
  benchmark::RegisterBenchmark("BM_PisarenkoRangeFast", BM_PisarenkoRangeFast)
      ->Arg(3)
      ->Arg(4)
      ->Arg(8);
  benchmark::RegisterBenchmark("BM_FourBucketNaive", BM_FourBucketNaive);
  benchmark::RegisterBenchmark("BM_MeseDensity", BM_MeseDensity)
      ->Args({3, 1024})
      ->Args({4, 1024})
      ->Args({8, 1024})
      ->Args({8, 4096});
  benchmark::RegisterBenchmark("BM_DopplerPair", BM_DopplerPair);
}

}  // namespace
}  // namespace tofpipe::core

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  tofpipe::core::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
