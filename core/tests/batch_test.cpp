// Batch SoA API: run() equals the per-pixel method calls, bad parameters fail at prepare(), and
// garbage input (random, zero, huge finite) never produces NaN/inf.
#include "tofpipe/core/batch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofpipe/core/baselines.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/mese_range.hpp"
#include "tofpipe/core/model_selection.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/pisarenko_fast.hpp"
#include "tofpipe/core/pisarenko_range.hpp"
#include "tofpipe/core/toeplitz.hpp"

#include "allocation_counter.hpp"

namespace tofpipe::core {
namespace {

using Cf = Complex<float>;

// Pixels as b[0..m] plus their SoA view.
struct Tile {
  int m = 0;
  std::vector<std::vector<Cf>> pixels;
  std::array<std::vector<float>, kMaxSize> re, im;

  MomentSpans spans() const {
    MomentSpans s;
    for (int j = 0; j <= m; ++j) {
      s.re[j] = re[j];
      s.im[j] = im[j];
    }
    return s;
  }
  void build_soa() {
    for (int j = 0; j <= m; ++j) {
      re[j].clear();
      im[j].clear();
      for (const auto& b : pixels) {
        re[j].push_back(b[j].real());
        im[j].push_back(b[j].imag());
      }
    }
  }
};

// Sparse + uniform responses with noise: K ≤ 3 returns, uniform part, Gaussian noise.
Tile realistic_tile(int m, std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.2, 5.5), weight(0.2, 1.0), uniform(0.0, 0.3);
  std::normal_distribution<double> noise(0.0, 0.01);
  Tile tile;
  tile.m = m;
  for (std::size_t p = 0; p < count; ++p) {
    std::vector<Complex<double>> b(m + 1);
    const int returns = 1 + int(p % 3);
    for (int k = 0; k < returns; ++k) {
      const double w = weight(rng) / (k + 1), phi = phase(rng);
      for (int j = 0; j <= m; ++j) b[j] += std::polar(w, j * phi);
    }
    b[0] += uniform(rng);  // a uniform part of total mass U adds U to b₀ and nothing to b_j≥1
    std::vector<Cf> bf(m + 1);
    for (int j = 0; j <= m; ++j)
      bf[j] = Cf(float(b[j].real() + noise(rng)), j == 0 ? 0.0f : float(b[j].imag() + noise(rng)));
    tile.pixels.push_back(bf);
  }
  tile.build_soa();
  return tile;
}

struct Outputs {
  std::vector<float> range, amplitude, direct, indirect, confidence;
  std::vector<std::uint8_t> returns, status;
  std::array<std::vector<float>, kMaxReturns> plane_range, plane_weight;  // returns_* planes
  explicit Outputs(std::size_t n)
      : range(n, -7),
        amplitude(n, -7),
        direct(n, -7),
        indirect(n, -7),
        confidence(n, -7),
        returns(n, 99),
        status(n, 99) {
    for (auto& v : plane_range) v.assign(n, -7);
    for (auto& v : plane_weight) v.assign(n, -7);
  }
  BatchOutputs spans() {
    BatchOutputs o{range, amplitude, direct, indirect, returns, confidence, status};
    for (int k = 0; k < kMaxReturns; ++k) {
      o.returns_range[k] = plane_range[k];
      o.returns_weight[k] = plane_weight[k];
    }
    return o;
  }
};

BatchParams params_for(Method method, int m) {
  BatchParams p;
  p.method = method;
  p.m = m;
  p.base_frequency_hz = 23e6;
  p.relative_threshold = 0.1f;
  return p;
}

TEST(Batch, NaiveEqualsPerPixelCalls) {
  const Tile tile = realistic_tile(3, 500, 1);
  const BatchSolver solver(params_for(Method::naive, 3));
  Outputs out(tile.pixels.size());
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
    const auto e = naive_range(tile.pixels[p][1], 23e6, 0.0f);
    EXPECT_EQ(out.range[p], e.range);
    EXPECT_EQ(out.amplitude[p], e.amplitude);
    EXPECT_EQ(out.status[p], static_cast<std::uint8_t>(e.status));
    EXPECT_EQ(out.returns[p], 1);
    EXPECT_EQ(out.confidence[p], 0.0f);
  }
}

TEST(Batch, TwoDiracEqualsPerPixelCalls) {
  const Tile tile = realistic_tile(4, 500, 2);
  BatchParams params = params_for(Method::two_dirac, 4);
  const BatchSolver solver(params);
  Outputs out(tile.pixels.size());
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  const TwoDiracParams<float> fit_params{.relative_weight_threshold = params.relative_threshold,
                                         .singular_tolerance = params.singular_tolerance,
                                         .min_separation_rad = params.min_separation_rad};
  for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
    const auto fit = two_dirac_fit<float>(tile.pixels[p], 23e6, fit_params);
    EXPECT_EQ(out.range[p], fit.returns > 0 ? fit.first.range : 0.0f);
    EXPECT_EQ(out.direct[p], fit.returns > 0 ? fit.first.amplitude : 0.0f);
    EXPECT_EQ(out.returns[p], fit.returns);
    EXPECT_EQ(out.status[p], static_cast<std::uint8_t>(fit.status));
  }
}

TEST(Batch, TwoFrequencyEqualsPerPixelCalls) {
  // Slots 1 and 2 carry 16 and 23 MHz (not harmonics): extended range c/(2·1 MHz).
  Tile tile;
  tile.m = 2;
  std::vector<double> truth;
  for (double d = 0.3; d < 140.0; d += 1.37) {
    truth.push_back(d);
    tile.pixels.push_back({Cf(1.0f, 0.0f), std::polar(1.0f, float(range_to_phase(d, 16e6))),
                           std::polar(0.9f, float(range_to_phase(d, 23e6)))});
  }
  tile.build_soa();
  BatchParams params = params_for(Method::two_frequency, 2);
  params.base_frequency_hz = 16e6;
  params.low_frequency_hz = 16e6;
  params.high_frequency_hz = 23e6;
  params.noise_sigma = 1e-3;
  const BatchSolver solver(params);
  const TwoFrequencyUnwrapper unwrapper(
      {.low_frequency_hz = 16e6, .high_frequency_hz = 23e6, .noise_sigma = 1e-3});
  Outputs out(tile.pixels.size());
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
    const auto e = unwrapper.solve(tile.pixels[p][1], tile.pixels[p][2]);
    EXPECT_EQ(out.range[p], e.range);
    EXPECT_EQ(out.status[p], static_cast<std::uint8_t>(PixelStatus::ok));
    EXPECT_NEAR(out.range[p], truth[p], 2e-3);
  }
}

TEST(Batch, PisarenkoEqualsPerPixelCalls) {
  // run() takes the tile path pisarenko_fast_batch (16 pixels per SIMD pass) with the fast
  // path's default options and the no-signal level min_amplitude (0 here); solve_pixel runs
  // pisarenko_fast. Same algorithm; vector and scalar code contract FMAs differently, and noisy
  // pixels with fewer returns than m are ill-conditioned in float (pisarenko_fast moves by up to
  // 1.2e-3 rad when b₁ changes by one ulp; pisarenko_batch_test), so: phase of the direct return
  // within kPisarenkoBatchPhaseTolerance, weights within 5e-3 b₀, statuses and return counts equal
  // (measured on these tiles: no status difference, see the printout).
  constexpr double kPisarenkoBatchPhaseTolerance = 2e-3;  // [rad], docs/conventions.md Sec. 6b
  const double meters_per_radian = kSpeedOfLight / (2.0 * kTwoPi * 23e6);
  const double ambiguity = kTwoPi * meters_per_radian;  // [m]
  PisarenkoOptions<float> options = pisarenko_fast_default_options();
  options.no_signal_level = 0.0f;
  const PisarenkoRangeOptions range_options{.relative_threshold = 0.1, .base_frequency_hz = 23e6};
  int compared = 0, not_identical = 0;
  double worst_rad = 0;
  for (int m : {1, 2, 3, 4, 8}) {
    const Tile tile = realistic_tile(m, 400, 10 + m);
    const BatchSolver solver(params_for(Method::pisarenko, m));
    Outputs out(tile.pixels.size());
    ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
    for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
      const std::string where = "m=" + std::to_string(m) + " p=" + std::to_string(p);
      const auto fit = pisarenko_fast(tile.pixels[p], options);
      const auto want = pisarenko_range<float>(fit, range_options);
      const PixelResult pixel = solver.solve_pixel(tile.pixels[p]);
      ASSERT_GE(want.direct_index, 0) << where;
      ASSERT_EQ(out.status[p], static_cast<std::uint8_t>(want.status)) << where;
      EXPECT_EQ(pixel.status, want.status) << where;
      EXPECT_EQ(out.returns[p], pixel.returns) << where;
      const float b0 = tile.pixels[p][0].real();
      const double range_error =
          std::abs(std::remainder(double(out.range[p]) - want.range_m, ambiguity));
      EXPECT_LE(range_error, kPisarenkoBatchPhaseTolerance * meters_per_radian) << where;
      EXPECT_NEAR(out.direct[p], want.direct, 5e-3f * b0) << where;
      EXPECT_NEAR(out.indirect[p], want.indirect, 5e-3f * b0) << where;
      EXPECT_EQ(out.amplitude[p], out.direct[p]) << where;
      worst_rad = std::max(worst_rad, range_error / meters_per_radian);
      not_identical += out.range[p] != want.range_m;
      ++compared;
      // Sec. 5.1 spelled out on the per-pixel fit: direct = first return ≥ 0.1 × the strongest,
      // indirect = the rest.
      float strongest = 0, total = 0;
      for (int k = 0; k < fit.count; ++k) {
        strongest = std::max(strongest, fit.weight[k]);
        total += fit.weight[k];
      }
      int first = -1;
      for (int k = 0; k < fit.count && first < 0; ++k)
        if (fit.weight[k] >= 0.1f * strongest && fit.weight[k] > 0) first = k;
      ASSERT_GE(first, 0);
      EXPECT_FLOAT_EQ(pixel.range, float(phase_to_range(fit.phase[first], 23e6)));
      EXPECT_EQ(pixel.direct, fit.weight[first]);
      EXPECT_NEAR(pixel.indirect, total - fit.weight[first], 1e-6f * total);
    }
  }
  std::printf(
      "pisarenko tile vs solve_pixel: %d pixels, %d ranges not bit-identical, worst %.2e "
      "rad\n",
      compared, not_identical, worst_rad);
}

TEST(Batch, TiledPisarenkoAgreesWithSolvePixel) {
  // Tiles with NaN, dark and indefinite pixels, estimate_b0 and the confidence: the tile path
  // reproduces solve_pixel's statuses, returns and confidence (tolerances as above).
  const double meters_per_radian = kSpeedOfLight / (2.0 * kTwoPi * 23e6);
  const double ambiguity = kTwoPi * meters_per_radian;
  for (int m : {2, 3, 5}) {
    for (bool estimate : {false, true}) {
      BatchParams params = params_for(Method::pisarenko, m);
      params.estimate_b0 = estimate;
      params.compute_confidence = true;
      Tile tile = realistic_tile(m, 300, 77 + m);
      for (std::size_t p = 0; p < tile.pixels.size(); p += 23) {
        auto& b = tile.pixels[p];
        if (p % 3 == 0) b[1] = Cf(std::numeric_limits<float>::quiet_NaN(), 0.0f);
        if (p % 3 == 1) std::fill(b.begin(), b.end(), Cf(0.0f, 0.0f));
        if (p % 3 == 2) b[0] = Cf(0.1f * std::abs(b[1]), 0.0f);  // |b₁| > b₀: B indefinite
      }
      tile.build_soa();
      const BatchSolver solver(params);
      Outputs out(tile.pixels.size());
      ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
      for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
        const std::string where = "m=" + std::to_string(m) + " p=" + std::to_string(p) +
                                  " estimate_b0=" + std::to_string(estimate);
        const PixelResult want = solver.solve_pixel(tile.pixels[p]);
        ASSERT_EQ(out.status[p], static_cast<std::uint8_t>(want.status)) << where;
        EXPECT_EQ(out.returns[p], want.returns) << where;
        const double range_error =
            std::abs(std::remainder(double(out.range[p]) - want.range, ambiguity));
        EXPECT_LE(range_error, 2e-3 * meters_per_radian) << where;
        const float b0 = std::abs(tile.pixels[p][0].real()) + 1e-30f;
        EXPECT_NEAR(out.direct[p], want.direct, 5e-3f * b0) << where;
        EXPECT_NEAR(out.indirect[p], want.indirect, 5e-3f * b0) << where;
        EXPECT_NEAR(out.confidence[p], want.confidence, 1e-2f) << where;
        for (int k = 1; k < kMaxReturns; ++k) {  // further returns: the same tolerances
          EXPECT_LE(std::abs(std::remainder(
                        double(out.plane_range[k][p]) - want.further_range[k - 1], ambiguity)),
                    2e-3 * meters_per_radian)
              << where << " plane " << k;
          EXPECT_NEAR(out.plane_weight[k][p], want.further_weight[k - 1], 5e-3f * b0)
              << where << " plane " << k;
        }
        EXPECT_TRUE(std::isfinite(out.range[p]) && std::isfinite(out.direct[p]) &&
                    std::isfinite(out.confidence[p]))
            << where;
      }
    }
  }
}

TEST(Batch, PisarenkoRangeOfASparseResponse) {
  // Theorem 2: two returns at 2 m and 4.5 m (weights 1, 0.5) are recovered exactly; range = 2 m.
  Tile tile;
  tile.m = 3;
  std::vector<Cf> b(4);
  for (int j = 0; j <= 3; ++j)
    b[j] = Cf(std::polar(1.0, j * range_to_phase(2.0, 23e6)) +
              std::polar(0.5, j * range_to_phase(4.5, 23e6)));
  tile.pixels.push_back(b);
  tile.build_soa();
  const BatchSolver solver(params_for(Method::pisarenko, 3));
  Outputs out(1);
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  EXPECT_EQ(out.status[0], static_cast<std::uint8_t>(PixelStatus::ok));
  EXPECT_NEAR(out.range[0], 2.0f, 1e-3f);
  EXPECT_NEAR(out.direct[0], 1.0f, 1e-3f);
  EXPECT_NEAR(out.indirect[0], 0.5f, 1e-3f);
  EXPECT_EQ(out.returns[0], 2);
}

// The MESE path spelled out per pixel: bias (Sec. 4.3, ε = 4·10⁻³ b₀), Eq. 2, first peak.
PixelResult mese_reference(std::vector<Cf> b) {
  PixelResult r;
  const bool biased = bias<float>(b, 4e-3f, BiasMode::raise_b0).changed;
  const auto model = mese_prepare<float>(b);
  r.amplitude = b[0].real();
  const auto peak =
      mese_range_fast<float>(model, {.relative_threshold = 0.1, .base_frequency_hz = 23e6});
  r.status = peak.status;
  r.range = peak.range_m;
  if (biased && r.status == PixelStatus::ok) r.status = PixelStatus::biased;
  return r;
}

// run() takes MESE pixels in tiles through mese_prepare_batch + mese_range_fast_batch; the batch
// Newton refinement packs several pixels' minima into SIMD lanes and may take one more step than
// the per-pixel mese_range_fast (mese_range.hpp), so the peak phase agrees to rounding of that
// refinement, not bit-exactly. 2e-5 rad ≈ 20 µm at 23 MHz: far below any ToF noise floor, and
// ~100× the float resolution of a phase near 2π it still resolves a wrong-peak choice (metres).
constexpr double kMeseBatchPhaseTolerance = 2e-5;  // [rad]
constexpr float kMeseBatchRangeTolerance =
    float(kMeseBatchPhaseTolerance * 299792458.0 / (4.0 * 3.14159265358979323846 * 23e6));  // [m]
// direct and the return weights of a MESE pixel are the Christoffel mass at its peaks
// (christoffel.hpp), evaluated by the SIMD christoffel_mass_batch at the batch-refined peak in
// run() and by the scalar christoffel_mass in solve_pixel: both roundings, and the slope of μ
// times the phase tolerance above. Relative to b₀; the worst seen is printed.
constexpr float kMeseBatchWeightTolerance = 1e-4f;

// Biased pixels: run() solves λ_min(A₀) of the pixels to bias 16 at a time (bias_batch), repeating
// bias<float>'s iteration per lane; the vectorised recursion contracts multiply-adds into FMAs
// differently from the scalar one, so b₀ := ε − λ_min(A₀) agrees to the float eigen solve's
// resolution (a few ε_float·‖B‖, bias_batch_test), not bit-exactly. Every other pixel's amplitude
// is compared exactly.
constexpr float kBiasedAmplitudeTolerance = 1e-5f;  // relative to the biased b₀

// A biased pixel's peak moves with that b₀: its density is the one just made singular-ish
// (λ_min = ε), so the range agrees to 1e-4 rad (≈ 0.1 mm at 23 MHz) rather than 2e-5. Measured
// worst: 2.1e-6 rad at -O3, 2.2e-5 rad at -O2 (the sanitizer build contracts FMAs differently).
constexpr double kBiasedPhaseTolerance = 1e-4;  // [rad]

void expect_mese_range(float got, const PixelResult& want, const std::string& where) {
  const double tolerance =
      want.status == PixelStatus::biased
          ? kMeseBatchRangeTolerance * (kBiasedPhaseTolerance / kMeseBatchPhaseTolerance)
          : kMeseBatchRangeTolerance;
  EXPECT_NEAR(got, want.range, tolerance) << where;
}

void expect_amplitude(float got, const PixelResult& want, const std::string& where) {
  if (want.status == PixelStatus::biased)
    EXPECT_NEAR(got, want.amplitude, kBiasedAmplitudeTolerance * want.amplitude) << where;
  else
    EXPECT_EQ(got, want.amplitude) << where;
}

TEST(Batch, MeseEqualsPerPixelCalls) {
  for (int m : {3, 4, 8}) {
    const Tile tile = realistic_tile(m, 400, 20 + m);
    const BatchSolver solver(params_for(Method::mese, m));
    Outputs out(tile.pixels.size());
    ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
    int ok = 0;
    for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
      const PixelResult want = mese_reference(tile.pixels[p]);
      EXPECT_EQ(out.status[p], static_cast<std::uint8_t>(want.status)) << "m=" << m << " p=" << p;
      const std::string where = "m=" + std::to_string(m) + " p=" + std::to_string(p);
      expect_mese_range(out.range[p], want, where);
      expect_amplitude(out.amplitude[p], want, where);
      ok += want.status == PixelStatus::ok || want.status == PixelStatus::biased;
    }
    EXPECT_GT(ok, 390);
  }
}

TEST(Batch, TiledMeseAgreesWithSolvePixel) {
  // Every MESE option through the tiled path against solve_pixel: partial last tile (400 =
  // 3·128 + 16), NaN / dark / indefinite / diffuse pixels mixed in, estimated b₀, no biasing, a
  // no-signal level, confidence; and adaptive, whose diffuse pixels take the same path.
  std::vector<BatchParams> configs;
  for (int m : {3, 4, 8}) {
    BatchParams p = params_for(Method::mese, m);
    configs.push_back(p);
    p.estimate_b0 = true;
    configs.push_back(p);
    p = params_for(Method::mese, m);
    p.apply_bias = false;
    p.min_amplitude = 0.5f;
    configs.push_back(p);
    p = params_for(Method::mese, m);
    p.compute_confidence = true;
    p.bias_mode = BiasMode::scale_harmonics;
    configs.push_back(p);
    p = params_for(Method::adaptive, m);
    p.noise_sigma = 0.01;  // realistic_tile's noise per component
    configs.push_back(p);
    p.estimate_b0 = true;
    p.compute_confidence = true;
    configs.push_back(p);
  }
  int compared = 0, not_identical = 0, adaptive_diffuse = 0;
  double worst_rad = 0, worst_weight = 0;
  for (const auto& params : configs) {
    Tile tile = realistic_tile(params.m, 400, 31 + params.m);
    for (std::size_t p = 0; p < tile.pixels.size(); p += 37) {
      auto& b = tile.pixels[p];
      if (p % 3 == 0) b[1] = Cf(std::numeric_limits<float>::quiet_NaN(), 0.0f);
      if (p % 3 == 1) std::fill(b.begin(), b.end(), Cf(0.0f, 0.0f));
      if (p % 3 == 2) b[0] = Cf(0.1f * std::abs(b[1]), 0.0f);  // |b₁| > b₀: B indefinite
    }
    for (std::size_t p = 5; p < tile.pixels.size(); p += 4) {
      // Wrapped Gaussian of width 1 rad at 0.01·p rad (diffuse for adaptive): e^{ijμ} e^{−j²/2}.
      for (int j = 0; j <= params.m; ++j)
        tile.pixels[p][j] = Cf(std::polar(std::exp(-0.5 * j * j), j * 0.01 * double(p)));
    }
    tile.build_soa();
    const BatchSolver solver(params);
    Outputs out(tile.pixels.size());
    ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
    for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
      const PixelResult want = solver.solve_pixel(tile.pixels[p]);
      const std::string where = "m=" + std::to_string(params.m) + " p=" + std::to_string(p) +
                                " estimate_b0=" + std::to_string(params.estimate_b0) +
                                " apply_bias=" + std::to_string(params.apply_bias) + " " +
                                std::string(to_string(params.method));
      ASSERT_EQ(out.status[p], static_cast<std::uint8_t>(want.status)) << where;
      expect_mese_range(out.range[p], want, where);
      expect_amplitude(out.amplitude[p], want, where);
      EXPECT_EQ(out.returns[p], want.returns) << where;
      // direct / weights: the Christoffel mass at the (batch-refined) peak, smooth in it.
      const float weight_tol = kMeseBatchWeightTolerance * std::max(out.amplitude[p], 1e-30f);
      EXPECT_NEAR(out.direct[p], want.direct, weight_tol) << where;
      EXPECT_NEAR(out.indirect[p], want.indirect, weight_tol) << where;
      worst_weight = std::max(worst_weight, double(std::abs(out.direct[p] - want.direct)) /
                                                std::max(out.amplitude[p], 1e-30f));
      for (int k = 1; k < kMaxReturns; ++k) {  // further peaks: refined as the first one
        PixelResult further = want;
        further.range = want.further_range[k - 1];
        expect_mese_range(out.plane_range[k][p], further, where + " plane " + std::to_string(k));
        EXPECT_NEAR(out.plane_weight[k][p], want.further_weight[k - 1], weight_tol) << where;
      }
      // Confidence is evaluated at the reported range: smooth in it, so the same tolerance scale.
      EXPECT_NEAR(out.confidence[p], want.confidence, 1e-3f) << where;
      worst_rad = std::max(worst_rad, std::abs(double(out.range[p]) - want.range) /
                                          (kMeseBatchRangeTolerance / kMeseBatchPhaseTolerance));
      not_identical += out.range[p] != want.range;
      compared += want.returns > 0;
      if (params.method == Method::adaptive) {
        ModelSelectionOptions<float> options;
        options.noise_sigma = float(params.noise_sigma * std::sqrt(2.0));
        adaptive_diffuse +=
            select_model<float>(tile.pixels[p], options).model == SceneModel::diffuse;
      }
    }
  }
  EXPECT_GT(compared, 3000);
  EXPECT_GT(adaptive_diffuse, 300);  // the adaptive configs did exercise the tiled MESE path
  std::printf(
      "MESE batch vs solve_pixel: %d of %d ranges not bit-identical, worst %.3g rad; worst "
      "direct %.3g b0\n",
      not_identical, compared, worst_rad, worst_weight);
}

TEST(Batch, MeseRangeOfOneReturnPlusUniformIsExact) {
  // One Dirac at 3 m plus a uniform part: the MESE is symmetric about the return, its peak is
  // the return (seed 000 Sec. 5.3).
  Tile tile;
  tile.m = 4;
  std::vector<Cf> b(5);
  for (int j = 0; j <= 4; ++j) b[j] = std::polar(0.8f, float(j * range_to_phase(3.0, 23e6)));
  b[0] += 0.3f;
  tile.pixels.push_back(b);
  tile.build_soa();
  const BatchSolver solver(params_for(Method::mese, 4));
  Outputs out(1);
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  EXPECT_EQ(out.status[0], static_cast<std::uint8_t>(PixelStatus::ok));
  EXPECT_NEAR(out.range[0], 3.0f, 1e-3f);
  EXPECT_EQ(out.returns[0], 1);
}

TEST(Batch, AdaptivePicksTheCheapestModelPerPixel) {
  const int m = 4;
  const double sigma = 1e-3;  // per real component
  std::mt19937 rng(77);
  std::normal_distribution<double> noise(0.0, sigma);
  Tile tile;
  tile.m = m;
  for (int p = 0; p < 300; ++p) {
    std::vector<Complex<double>> b(m + 1);
    const int kind = p % 3;  // 0: one return, 1: two returns, 2: smooth (diffuse)
    if (kind == 0) {
      for (int j = 0; j <= m; ++j) b[j] = std::polar(1.0, j * (0.5 + 0.01 * p));
    } else if (kind == 1) {
      for (int j = 0; j <= m; ++j)
        b[j] = std::polar(1.0, j * 1.0) + std::polar(0.6, j * (2.5 + 0.005 * p));
    } else {
      // Wrapped Gaussian of width 1 rad at 2 rad: b_j = e^{ij·2} e^{−j²σ²/2}.
      for (int j = 0; j <= m; ++j) b[j] = std::polar(std::exp(-0.5 * j * j), 2.0 * j);
    }
    std::vector<Cf> bf(m + 1);
    for (int j = 0; j <= m; ++j)
      bf[j] = Cf(float(b[j].real() + noise(rng)), j ? float(b[j].imag() + noise(rng)) : 0.0f);
    tile.pixels.push_back(bf);
  }
  tile.build_soa();
  BatchParams params = params_for(Method::adaptive, m);
  params.noise_sigma = sigma;
  const BatchSolver solver(params);
  const BatchSolver mese(params_for(Method::mese, m));
  Outputs out(tile.pixels.size());
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  int counts[4] = {0, 0, 0, 0};
  ModelSelectionOptions<float> options;
  options.noise_sigma = float(sigma * std::sqrt(2.0));
  options.max_returns = m - 2;      // BatchSolver::decide_model's cap (adaptive_max_sparse_returns)
  options.eigen_tolerance = 1e-3f;  // and its eigen bracket
  int sparse_to_mese = 0;
  for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
    auto decision = select_model<float>(tile.pixels[p], options);
    ++counts[static_cast<int>(decision.model)];
    // adaptive's policy (BatchParams::adaptive_max_sparse_returns = 0 → m − 2): sparse with more
    // returns is solved as diffuse.
    if (decision.model == SceneModel::sparse && decision.returns > m - 2) {
      decision.model = SceneModel::diffuse;
      ++sparse_to_mese;
    }
    PixelResult want;
    if (decision.model == SceneModel::single_return) {
      const auto e = naive_range(tile.pixels[p][1], 23e6, 0.0f);
      want.range = e.range;
    } else if (decision.model == SceneModel::sparse) {
      // The decision's own K-return fit (or Pisarenko of order K at its λ_min), first return.
      const auto fit = decision.fit.count > 0
                           ? decision.fit
                           : pisarenko_fit<float>(tile.pixels[p], decision.lambda_min,
                                                  decision.kernel_shift, decision.returns);
      want.range =
          pisarenko_range<float>(fit, {.relative_threshold = 0.1, .base_frequency_hz = 23e6})
              .range_m;
    } else if (decision.model == SceneModel::diffuse) {
      want = mese.solve_pixel(tile.pixels[p]);
    }
    if (decision.model == SceneModel::diffuse) {
      // run() takes diffuse pixels through the tiled MESE batch path (see
      // kMeseBatchPhaseTolerance).
      EXPECT_NEAR(out.range[p], want.range, kMeseBatchRangeTolerance) << "pixel " << p;
    } else {
      EXPECT_EQ(out.range[p], want.range) << "pixel " << p;
    }
    if (p % 3 == 0) {
      EXPECT_NEAR(out.range[p], phase_to_range(0.5 + 0.01 * p, 23e6), 0.02);
    }
    if (p % 3 == 1 && decision.model == SceneModel::sparse) {
      EXPECT_NEAR(out.range[p], phase_to_range(1.0, 23e6), 0.02) << "pixel " << p;
    }
  }
  // Each scene kind was recognised for most of its pixels (A's selection, our dispatch).
  EXPECT_GT(counts[static_cast<int>(SceneModel::single_return)], 80);
  EXPECT_GT(counts[static_cast<int>(SceneModel::sparse)], 80);
  EXPECT_GT(counts[static_cast<int>(SceneModel::diffuse)], 80);
  EXPECT_LT(sparse_to_mese, 20);  // the policy re-routes only the few noise-made K > m − 2 fits
}

TEST(Batch, ConfidenceFromSmoothedDensityBounds) {
  // Sec. 5.2: a sharp return leaves the smoothed density at the range nearly determined
  // (lower/upper → 1); a uniform part or a diffuse response widens the band.
  const auto moments = [](double uniform, double width) {
    std::vector<Cf> b(5);
    for (int j = 0; j <= 4; ++j)
      b[j] = Cf(std::polar(std::exp(-0.5 * width * width * j * j), 2.0 * j));
    b[0] += float(uniform);
    return b;
  };
  for (Method method : {Method::mese, Method::pisarenko, Method::naive}) {
    BatchParams params = params_for(method, 4);
    params.compute_confidence = true;
    const BatchSolver solver(params);
    const float sharp = solver.solve_pixel(moments(0.0, 0.0)).confidence;
    const float with_uniform = solver.solve_pixel(moments(1.0, 0.0)).confidence;
    const float diffuse = solver.solve_pixel(moments(0.0, 1.0)).confidence;
    EXPECT_GT(sharp, 0.9f) << to_string(method);
    EXPECT_LT(with_uniform, 0.5f * sharp) << to_string(method);
    EXPECT_LT(diffuse, 0.2f) << to_string(method);
    EXPECT_GT(diffuse, 0.0f) << to_string(method);
  }
  // Off by default.
  EXPECT_EQ(BatchSolver(params_for(Method::mese, 4)).solve_pixel(moments(0.0, 0.0)).confidence,
            0.0f);
  BatchParams bad = params_for(Method::mese, 4);
  bad.compute_confidence = true;
  bad.confidence_poisson_r = 1.0f;
  EXPECT_THROW(BatchSolver{bad}, std::invalid_argument);
}

TEST(Batch, RunDoesNotAllocate) {
  for (Method method : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                        Method::pisarenko, Method::adaptive}) {
    const Tile tile = realistic_tile(4, 300, 99);
    BatchParams params = params_for(method, 4);
    params.compute_confidence = true;
    const BatchSolver solver(params);
    Outputs out(tile.pixels.size());
    const MomentSpans spans = tile.spans();
    const BatchOutputs outputs = out.spans();
    g_allocations = 0;
    g_count_allocations = true;
    const bool ran = solver.run(spans, outputs);
    g_count_allocations = false;
    EXPECT_TRUE(ran);
    EXPECT_EQ(g_allocations.load(), 0) << to_string(method);
  }
}

TEST(Batch, StabilityWhereMethodsFail) {
  // Issue "Core numerics", stability cases, for every method through the batch API.
  const double f = 23e6, wrap_range = unambiguous_range(f);
  std::mt19937 rng(123);
  std::normal_distribution<float> noise10(0.0f, 0.1f);  // SNR 10:1
  for (int m : {1, 4}) {
    for (Method method : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                          Method::pisarenko, Method::adaptive}) {
      BatchParams params = params_for(method, m);
      if ((method == Method::two_frequency && m < 2) || (method == Method::two_dirac && m < 4)) {
        EXPECT_THROW(BatchSolver{params}, std::invalid_argument);
        continue;
      }
      const BatchSolver solver(params);
      const std::string what = std::string(to_string(method)) + " m=" + std::to_string(m);
      // Zero signal and b₀ ≈ 0.
      EXPECT_EQ(solver.solve_pixel(std::vector<Cf>(m + 1)).status, PixelStatus::no_signal) << what;
      std::vector<Cf> tiny(m + 1, Cf(1e-38f, 0.0f));
      const auto t = solver.solve_pixel(tiny);
      EXPECT_TRUE(std::isfinite(t.range) && t.range >= 0.0f) << what;
      // A single return at the 0/2π wrap: range just below c/(2f), never beyond.
      std::vector<Cf> wrap(m + 1);
      for (int j = 0; j <= m; ++j) wrap[j] = std::polar(1.0f, float(j * (kTwoPi - 2e-3)));
      wrap[0] += 0.05f;
      const auto w = solver.solve_pixel(wrap);
      EXPECT_GE(w.range, 0.0f) << what;
      EXPECT_LT(w.range, float(wrap_range)) << what;
      const float expected = float(phase_to_range(kTwoPi - 2e-3, f));
      const float circular = std::min(std::fabs(w.range - expected),
                                      float(wrap_range) - std::fabs(w.range - expected));
      EXPECT_LT(circular, 0.02f) << what << " range " << w.range;
      // SNR 10:1 on two returns: bounded and flagged, never NaN.
      for (int trial = 0; trial < 200; ++trial) {
        std::vector<Cf> b(m + 1);
        for (int j = 0; j <= m; ++j)
          b[j] = std::polar(1.0f, j * 1.0f) + std::polar(0.5f, j * 2.0f) +
                 Cf(noise10(rng), j ? noise10(rng) : 0.0f);
        const auto r = solver.solve_pixel(b);
        ASSERT_TRUE(std::isfinite(r.range) && std::isfinite(r.amplitude) &&
                    std::isfinite(r.direct) && std::isfinite(r.indirect))
            << what;
        ASSERT_GE(r.range, 0.0f) << what;
        ASSERT_LT(r.range, float(wrap_range)) << what;
      }
    }
  }
}

TEST(Batch, UnmeasuredB0IsEstimated) {
  // Sec. 4.3: without b₀ (re[0] = 0), estimate it from sparsity; a sparse response keeps its
  // range under Pisarenko and MESE.
  std::vector<Cf> b(4);
  for (int j = 1; j <= 3; ++j)
    b[j] = Cf(std::polar(1.0, j * range_to_phase(2.5, 23e6)) +
              std::polar(0.4, j * range_to_phase(5.0, 23e6)));
  for (Method method : {Method::pisarenko, Method::mese}) {
    BatchParams params = params_for(method, 3);
    EXPECT_EQ(BatchSolver(params).solve_pixel(b).status, PixelStatus::no_signal);
    params.estimate_b0 = true;
    const auto r = BatchSolver(params).solve_pixel(b);
    EXPECT_TRUE(r.status == PixelStatus::ok || r.status == PixelStatus::biased)
        << to_string(method) << " " << to_string(r.status);
    EXPECT_NEAR(r.range, 2.5f, 0.02f) << to_string(method);
  }
}

TEST(Batch, BadParametersFailAtPrepare) {
  const auto rejects = [](BatchParams p) {
    EXPECT_THROW(BatchSolver{p}, std::invalid_argument) << "method " << to_string(p.method);
  };
  BatchParams p = params_for(Method::naive, 3);
  p.m = 0;
  rejects(p);
  p.m = kMaxOrder + 1;
  rejects(p);
  p = params_for(Method::naive, 3);
  p.base_frequency_hz = 0;
  rejects(p);
  p = params_for(Method::naive, 3);
  p.relative_threshold = 1.5f;
  rejects(p);
  p = params_for(Method::naive, 3);
  p.min_amplitude = -1.0f;
  rejects(p);
  rejects(params_for(Method::two_dirac, 3));  // needs b_1..b_4
  p = params_for(Method::two_frequency, 3);
  p.harmonic_high = 4;  // > m
  rejects(p);
  p = params_for(Method::two_frequency, 3);
  p.noise_sigma = 0;
  rejects(p);
  p = params_for(Method::naive, 3);
  p.method = static_cast<Method>(42);
  rejects(p);
  // The message names the field and value.
  try {
    BatchParams bad = params_for(Method::naive, 3);
    bad.m = 12;
    BatchSolver solver(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("m must be in 1..8, got 12"), std::string::npos);
  }
}

TEST(Batch, ShapeMismatchWritesNothing) {
  const Tile tile = realistic_tile(3, 10, 3);
  const BatchSolver solver(params_for(Method::naive, 3));
  Outputs out(tile.pixels.size());
  MomentSpans spans = tile.spans();
  spans.im[2] = spans.im[2].first(5);
  EXPECT_FALSE(solver.run(spans, out.spans()));
  EXPECT_EQ(out.range[0], -7.0f);
  Outputs short_out(3);
  EXPECT_FALSE(solver.run(tile.spans(), short_out.spans()));
  EXPECT_TRUE(solver.run(MomentSpans{}, BatchOutputs{}));      // empty run
  EXPECT_FALSE(BatchSolver{}.run(tile.spans(), out.spans()));  // not prepared
  // Optional outputs: only status requested.
  std::vector<std::uint8_t> status(tile.pixels.size(), 99);
  EXPECT_TRUE(solver.run(tile.spans(), BatchOutputs{.status = status}));
  EXPECT_EQ(status[0], static_cast<std::uint8_t>(PixelStatus::ok));
}

TEST(Batch, GarbageInputNeverProducesNaN) {
  std::vector<BatchParams> configs;
  for (int m : {3, 4, 8}) {
    configs.push_back(params_for(Method::naive, m));
    configs.push_back(params_for(Method::two_frequency, m));
    configs.push_back(params_for(Method::two_dirac, m));
    configs.push_back(params_for(Method::pisarenko, m));
    configs.push_back(params_for(Method::mese, m));
    configs.push_back(params_for(Method::adaptive, m));
  }
  for (auto& c : configs)
    if (c.method == Method::mese || c.method == Method::pisarenko) c.compute_confidence = true;
  configs.erase(configs.begin() + 2);  // two_dirac at m = 3 is invalid
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> any(-1.0f, 1.0f);
  for (const auto& params : configs) {
    const BatchSolver solver(params);
    Tile tile;
    tile.m = params.m;
    for (int p = 0; p < 3000; ++p) {
      std::vector<Cf> b(params.m + 1);
      const float scale = p % 4 == 0 ? 0.0f : (p % 4 == 1 ? 1e37f : (p % 4 == 2 ? 1.0f : 1e-35f));
      for (auto& z : b) z = Cf(any(rng) * scale, any(rng) * scale);
      tile.pixels.push_back(b);
    }
    tile.build_soa();
    Outputs out(tile.pixels.size());
    ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
    for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
      ASSERT_TRUE(std::isfinite(out.range[p]) && std::isfinite(out.amplitude[p]) &&
                  std::isfinite(out.direct[p]) && std::isfinite(out.indirect[p]))
          << to_string(params.method) << " m=" << params.m << " pixel " << p;
      ASSERT_GE(out.confidence[p], 0.0f);
      ASSERT_LE(out.confidence[p], 1.0f);
      ASSERT_LE(out.status[p], static_cast<std::uint8_t>(PixelStatus::bad_parameter));
      for (int k = 0; k < kMaxReturns; ++k)
        ASSERT_TRUE(std::isfinite(out.plane_range[k][p]) && std::isfinite(out.plane_weight[k][p]))
            << to_string(params.method) << " m=" << params.m << " pixel " << p << " plane " << k;
      if (p % 4 == 0) {
        EXPECT_EQ(out.status[p], static_cast<std::uint8_t>(PixelStatus::no_signal));
      }
    }
  }
}

TEST(Batch, NonFiniteInputIsInvalidMeasurement) {
  const BatchSolver solver(params_for(Method::naive, 3));
  std::vector<Cf> b(4, Cf(1, 0));
  b[2] = Cf(std::numeric_limits<float>::infinity(), 0);
  const auto r = solver.solve_pixel(b);
  EXPECT_EQ(r.status, PixelStatus::invalid_measurement);
  EXPECT_EQ(r.range, 0.0f);
  EXPECT_EQ(solver.solve_pixel(std::span<const Cf>(b).first(3)).status, PixelStatus::bad_parameter);
}

// ---- returns_* planes: every return a method finds, ascending in range ----------------------

struct Dirac {
  double range_m, weight;  // [m], [moment units]
};

// Moments of K Diracs plus a uniform part of total mass `uniform` at 23 MHz (seed 000 Sec. 3.1,
// Eq. 1): b_j = Σ_k w_k e^{i j φ_k}, φ_k = 4π f d_k / c; the uniform part adds its mass to b₀
// only. Pixel p shifts every return by p · `step` [m] so that a tile is not one pixel repeated.
Tile dirac_tile(int m, const std::vector<Dirac>& returns, double uniform, std::size_t count,
                double step = 1e-3) {
  Tile tile;
  tile.m = m;
  for (std::size_t p = 0; p < count; ++p) {
    std::vector<Cf> b(m + 1);
    for (int j = 0; j <= m; ++j) {
      Complex<double> z = j == 0 ? uniform : 0.0;
      for (const auto& r : returns)
        z += std::polar(r.weight, j * range_to_phase(r.range_m + double(p) * step, 23e6));
      b[j] = Cf(float(z.real()), j == 0 ? 0.0f : float(z.imag()));
    }
    tile.pixels.push_back(b);
  }
  tile.build_soa();
  return tile;
}

// Planes 0..K−1 are the K returns (range within range_tol [m], weight within weight_tol of the
// truth), planes K.. are 0; plane 0 = range / direct.
void expect_planes(const Outputs& out, std::size_t p, const std::vector<Dirac>& truth, double step,
                   float range_tol, float weight_tol, const std::string& where) {
  const std::size_t count = truth.size();
  ASSERT_EQ(out.returns[p], count) << where << " p=" << p;
  EXPECT_EQ(out.plane_range[0][p], out.range[p]) << where;
  EXPECT_EQ(out.plane_weight[0][p], out.direct[p]) << where;
  for (std::size_t k = 0; k < std::size_t(kMaxReturns); ++k) {
    const std::string at = where + " p=" + std::to_string(p) + " plane " + std::to_string(k);
    if (k >= count) {
      EXPECT_EQ(out.plane_range[k][p], 0.0f) << at;
      EXPECT_EQ(out.plane_weight[k][p], 0.0f) << at;
      continue;
    }
    EXPECT_NEAR(out.plane_range[k][p], truth[k].range_m + double(p) * step, range_tol) << at;
    EXPECT_NEAR(out.plane_weight[k][p], truth[k].weight, weight_tol) << at;
  }
}

TEST(Batch, TwoDiracsFillReturnPlanesZeroAndOne) {
  // Theorem 2 (seed 000 Sec. 3.3): the K-Dirac fit of exact moments is the truth, so Pisarenko,
  // adaptive's sparse model and the two-Dirac closed form (Godbaz et al., baselines.hpp) all
  // report both returns — direct 1.2 m (weight 1) and the second path 3.1 m (0.6) — in planes 0
  // and 1 (ascending range), planes 2, 3 zero. 130 pixels: one full 128-pixel tile and a partial.
  const std::vector<Dirac> truth = {{1.2, 1.0}, {3.1, 0.6}};
  const double step = 1e-3;
  const Tile tile = dirac_tile(4, truth, 0.01, 130, step);
  for (Method method : {Method::pisarenko, Method::adaptive, Method::two_dirac}) {
    BatchParams params = params_for(method, 4);
    params.noise_sigma = 1e-4;  // exact moments: adaptive's χ² test accepts the K = 2 fit
    const BatchSolver solver(params);
    Outputs out(tile.pixels.size());
    ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
    for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
      expect_planes(out, p, truth, step, 5e-3f, 1e-2f, std::string(to_string(method)));
      // solve_pixel reports the same further return.
      const PixelResult pixel = solver.solve_pixel(tile.pixels[p]);
      EXPECT_NEAR(pixel.further_range[0], out.plane_range[1][p], 1e-3f) << to_string(method);
      EXPECT_NEAR(pixel.further_weight[0], out.plane_weight[1][p], 1e-3f) << to_string(method);
    }
  }
}

TEST(Batch, ThreeDiracsFillThreeReturnPlanes) {
  // Three returns need m ≥ 6 for adaptive (a K-return sparse decision needs K ≤ m − 2 at the
  // default adaptive_max_sparse_returns) — Pisarenko resolves K ≤ m (Theorem 2).
  const std::vector<Dirac> truth = {{0.8, 1.0}, {2.5, 0.7}, {4.4, 0.5}};
  const double step = 5e-4;
  for (int m : {6, 8}) {
    const Tile tile = dirac_tile(m, truth, 0.01, 140, step);
    for (Method method : {Method::pisarenko, Method::adaptive}) {
      BatchParams params = params_for(method, m);
      params.noise_sigma = 1e-4;
      const BatchSolver solver(params);
      Outputs out(tile.pixels.size());
      ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
      for (std::size_t p = 0; p < tile.pixels.size(); ++p)
        expect_planes(out, p, truth, step, 5e-3f, 1e-2f,
                      std::string(to_string(method)) + " m=" + std::to_string(m));
    }
  }
}

// Measured: 0.22 mm (plane 0), 0.36 mm (plane 1) at m = 8, uniform 0.05.
constexpr float kMeseTwoPeakRangeTolerance = 2e-3f;  // [m]
constexpr double kMeseTwoPeakUniform = 0.05;
constexpr float kMeseTwoPeakWeightTolerance = 1e-3f;  // [units of b]; measured 6e-5

TEST(Batch, MeseFurtherPeaksFillReturnPlanes) {
  // Two well separated returns plus a uniform floor: the MESE (Eq. 2) has one peak near each
  // (Sec. 5.3), both above the 0.1 relative threshold. A MESE peak is pulled by the other return
  // (finite m), so the range tolerance is the measured error with a 5× margin. The weights are
  // the Christoffel mass at each peak (christoffel.hpp): for returns this far apart, w + u/(m + 1)
  // (the uniform share within the resolution), which the truth's weights plus 0.05/9 are.
  const std::vector<Dirac> truth = {{1.2, 1.0}, {3.1, 0.6}};
  const double step = 1e-3;
  const Tile tile = dirac_tile(8, truth, kMeseTwoPeakUniform, 130, step);
  const BatchSolver solver(params_for(Method::mese, 8));
  Outputs out(tile.pixels.size());
  ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
  std::vector<Dirac> mass = truth;  // w + u/(m + 1)
  for (Dirac& d : mass) d.weight += kMeseTwoPeakUniform / 9;
  double worst = 0;
  for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
    for (int k = 0; k < 2; ++k)
      worst = std::max(worst, std::abs(out.plane_weight[k][p] - mass[k].weight));
    expect_planes(out, p, mass, step, kMeseTwoPeakRangeTolerance, kMeseTwoPeakWeightTolerance,
                  "mese");
  }
  std::printf("MESE two peaks: worst |weight - (w + u/(m+1))| %.3g\n", worst);
}

TEST(Batch, ReturnPlanesAreTheReturnsInAscendingRange) {
  // On noisy sparse + uniform tiles, every method: plane 0 = (range, direct) when there is a
  // return, planes 1..min(returns, kMaxReturns) − 1 ascend in range with weights ≥ 0, every plane
  // from `returns` on is 0 — so return_count and the non-zero planes agree.
  for (int m : {3, 4, 8}) {
    const Tile tile = realistic_tile(m, 300, 50 + m);
    for (Method method : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                          Method::pisarenko, Method::adaptive}) {
      if (method == Method::two_dirac && m < 4) continue;
      BatchParams params = params_for(method, m);
      params.noise_sigma = 0.01;
      const BatchSolver solver(params);
      Outputs out(tile.pixels.size());
      ASSERT_TRUE(solver.run(tile.spans(), out.spans()));
      int several = 0;
      for (std::size_t p = 0; p < tile.pixels.size(); ++p) {
        const std::string where =
            std::string(to_string(method)) + " m=" + std::to_string(m) + " p=" + std::to_string(p);
        const int filled = std::min<int>(out.returns[p], kMaxReturns);
        several += filled > 1;
        EXPECT_EQ(out.plane_range[0][p], filled > 0 ? out.range[p] : 0.0f) << where;
        EXPECT_EQ(out.plane_weight[0][p], filled > 0 ? out.direct[p] : 0.0f) << where;
        for (int k = 1; k < kMaxReturns; ++k) {
          if (k >= filled) {
            EXPECT_EQ(out.plane_range[k][p], 0.0f) << where << " plane " << k;
            EXPECT_EQ(out.plane_weight[k][p], 0.0f) << where << " plane " << k;
          } else {
            EXPECT_GT(out.plane_range[k][p], out.plane_range[k - 1][p]) << where << " plane " << k;
            EXPECT_GE(out.plane_weight[k][p], 0.0f) << where << " plane " << k;
          }
        }
      }
      // The sparse methods see the tile's 2- and 3-return pixels.
      if (method == Method::pisarenko || method == Method::mese || method == Method::two_dirac) {
        EXPECT_GT(several, 30) << to_string(method) << " m=" << m;
      }
    }
  }
}

TEST(Batch, MethodNamesRoundTrip) {
  for (auto m : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                 Method::pisarenko, Method::adaptive})
    EXPECT_EQ(method_from_string(to_string(m)), m);
  EXPECT_FALSE(method_from_string("fourier").has_value());
}

}  // namespace
}  // namespace tofpipe::core
