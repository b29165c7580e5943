// range_bench: RangePipeline::process at 320×240 per method, order / frequency (m = 3 at 23 MHz,
// m = 4 at 16 MHz: issue 5's configurations) and thread count (issue 5: 30 fps at 320×240 on 2
// cores with sim, calibration and range running; results in docs/range.md). Input: a frame of
// 1–3 Diracs per pixel plus a uniform part and noise σ = 3e-3 b₀ (the mix of single, sparse and
// diffuse pixels of the reference scenes), biased as the calibration node hands it on (λ_min ≥
// ε·b₀, ε = 4e-3).
//   BM_RangeProcess/<method>/m:<3|4>/threads:<n>/extras:<0|1|2>   frames/s in the counter "fps";
//   extras = 0: no bounds; 1: Karlsson–Georgiou confidence; 2: confidence and range interval.
//   build/bench/range_bench --benchmark_filter='mese/m:3/threads:1'
#include <benchmark/benchmark.h>

#include <array>
#include <complex>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/range/range_pipeline.hpp"

namespace {

using tofpipe::core::Method;
constexpr std::uint32_t kW = 320, kH = 240;

double frequency_of(std::uint32_t m) {
  return m == 3 ? 23e6 : 16e6;  // issue 5: m = 3 at 23 MHz, m = 4 at 16 MHz
}

std::unique_ptr<tofpipe::msgs::MomentFrame> make_frame(std::uint32_t m) {
  auto frame = std::make_unique<tofpipe::msgs::MomentFrame>();
  frame->width = kW;
  frame->height = kH;
  frame->m = m;
  frame->base_frequency_hz = frequency_of(m);
  const std::size_t n = std::size_t(kW) * kH;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> range(0.5, 6.0), weight(0.1, 1.0);
  std::normal_distribution<double> noise(0.0, 3e-3);
  for (std::size_t p = 0; p < n; ++p) {
    std::array<std::complex<double>, tofpipe::core::kMaxSize> b{};
    b[0] = 0.05 * double(p % 4);
    for (std::size_t k = 0; k < 1 + p % 3; ++k) {
      const double phi =
          4 * std::numbers::pi * frequency_of(m) * range(rng) / tofpipe::core::kSpeedOfLight;
      const double w = weight(rng);
      for (std::uint32_t j = 0; j <= m; ++j) b[j] += w * std::polar(1.0, j * phi);
    }
    std::array<tofpipe::core::Complex<float>, tofpipe::core::kMaxSize> bf{};
    for (std::uint32_t j = 0; j <= m; ++j)
      bf[j] = {float(b[j].real() + (j ? noise(rng) : 0.0)),
               j == 0 ? 0.0f : float(b[j].imag() + noise(rng))};
    // The calibration node's fast_bias proves λ_min ≥ (1 + 1e-4)·ε·b₀ of what it hands on;
    // core::bias<float> lands λ_min up to ≈ 1 % below its target (measured: 0.990–1.000·ε at a
    // 1.01·ε target, i.e. 9–13 % of the pixels under the range stage's acceptance, which then
    // biases them again), so bias to 5 % above: every pixel is accepted, as from the node.
    tofpipe::core::bias<float>(std::span<tofpipe::core::Complex<float>>(bf.data(), m + 1),
                               4e-3f * 1.05f, tofpipe::core::BiasMode::raise_b0);
    for (std::uint32_t j = 0; j <= m; ++j) {
      frame->moments_re[j * n + p] = bf[j].real();
      frame->moments_im[j * n + p] = bf[j].imag();
    }
    frame->status[p] = 0;
  }
  return frame;
}

void BM_RangeProcess(benchmark::State& state, Method method) {
  const auto m = std::uint32_t(state.range(0));
  static const auto frame3 = make_frame(3), frame4 = make_frame(4);
  const auto& frame = m == 3 ? frame3 : frame4;
  tofpipe::range::RangeConfig config;
  config.method = method;
  config.threads = std::uint32_t(state.range(1));
  config.compute_confidence = state.range(2) >= 1;
  config.compute_range_interval = state.range(2) >= 2;
  config.intrinsics = tofpipe::range::intrinsics_from_fov(kW, kH, 74.0);
  config.solver.noise_sigma = 3e-3;
  tofpipe::range::RangePipeline pipeline;
  pipeline.prepare(config, kW, kH, m, frequency_of(m));
  auto out = std::make_unique<tofpipe::msgs::RangeFrame>();
  auto cloud = std::make_unique<tofpipe::msgs::PointCloud>();
  for (auto _ : state) {
    pipeline.process(*frame, *out, cloud.get());
    benchmark::DoNotOptimize(out->range_m[0]);
  }
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["px/s"] =
      benchmark::Counter(double(state.iterations()) * kW * kH, benchmark::Counter::kIsRate);
}

void register_all() {
  for (Method m : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                   Method::pisarenko, Method::adaptive}) {
    benchmark::RegisterBenchmark(
        ("BM_RangeProcess/" + std::string(tofpipe::core::to_string(m))).c_str(),
        [m](benchmark::State& s) { BM_RangeProcess(s, m); })
        ->ArgNames({"m", "threads", "extras"})
        ->ArgsProduct({m == Method::two_dirac ? std::vector<std::int64_t>{4}
                                              : std::vector<std::int64_t>{3, 4},
                       {1, 2},
                       {0, 1, 2}})
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
