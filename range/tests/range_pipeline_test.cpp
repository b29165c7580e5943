// RangePipeline on synthetic MomentFrames with known answers. Moments of K Diracs:
// b_j = Σ_k w_k e^{i j φ_k}, φ_k = 4π f d_k / c (seed 000 Sec. 3.1, conventions.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "../../core/tests/allocation_counter.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/model_selection.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/range/range_pipeline.hpp"

namespace tofpipe::range {
namespace {

using core::Method;
using core::PixelStatus;

constexpr double kF = 23e6;  // [Hz]
constexpr std::uint32_t kW = 40, kH = 30;

struct Dirac {
  double range_m, weight;
};

double phase_of(double range_m, double f = kF) {
  return 4.0 * std::numbers::pi * f * range_m / core::kSpeedOfLight;
}

// Writes the moments of `returns` (+ uniform mass `uniform`, i.e. density uniform/2π) to pixel p.
void set_pixel(msgs::MomentFrame& frame, std::size_t p, const std::vector<Dirac>& returns,
               double uniform = 0) {
  const std::size_t n = std::size_t(frame.width) * frame.height;
  for (std::uint32_t j = 0; j <= frame.m; ++j) {
    std::complex<double> b = j == 0 ? uniform : 0.0;
    for (const auto& r : returns) b += r.weight * std::polar(1.0, double(j) * phase_of(r.range_m));
    frame.moments_re[j * n + p] = float(b.real());
    frame.moments_im[j * n + p] = j == 0 ? 0.0f : float(b.imag());
  }
  frame.status[p] = std::uint8_t(PixelStatus::ok);
}

std::unique_ptr<msgs::MomentFrame> make_frame(std::uint32_t m) {
  auto frame = std::make_unique<msgs::MomentFrame>();
  frame->width = kW;
  frame->height = kH;
  frame->m = m;
  frame->base_frequency_hz = kF;
  frame->b0_source = msgs::MomentFrame::B0_MEASURED;
  frame->header.sequence = 41;
  frame->header.stamp_capture_ns = 123456789;
  frame->header.sensor_id = 2;
  return frame;
}

RangeConfig config_for(Method method, std::uint32_t threads = 1) {
  RangeConfig c;
  c.method = method;
  c.threads = threads;
  c.intrinsics = intrinsics_from_fov(kW, kH, 74.0);
  c.solver.noise_sigma = 1e-4;  // noise-free synthetic moments (b₀ ~ 1)
  c.compute_range_interval = true;
  c.max_returns = msgs::Limits::MAX_RETURNS;  // every returns_* plane (the node's default is 1)
  return c;
}

void expect_finite(const msgs::RangeFrame& out, const msgs::PointCloud& cloud, float unambiguous) {
  const std::size_t n = std::size_t(kW) * kH;
  for (std::size_t p = 0; p < n; ++p) {
    ASSERT_TRUE(std::isfinite(out.range_m[p])) << p;
    ASSERT_GE(out.range_m[p], 0.0f) << p;
    ASSERT_LT(out.range_m[p], unambiguous) << p;
    for (float v :
         {out.amplitude[p], out.direct[p], out.indirect[p], out.confidence[p], out.range_lower_m[p],
          out.range_upper_m[p], out.returns_range_m[p], out.returns_weight[p], cloud.x[p],
          cloud.y[p], cloud.z[p], cloud.intensity[p], cloud.confidence[p]})
      ASSERT_TRUE(std::isfinite(v)) << p;
    ASSERT_GE(out.confidence[p], 0.0f);
    ASSERT_LE(out.confidence[p], 1.0f);
    for (std::size_t k = 0; k < out.max_returns; ++k) {
      ASSERT_TRUE(std::isfinite(out.returns_weight[k * n + p])) << p << " plane " << k;
      ASSERT_GE(out.returns_range_m[k * n + p], 0.0f) << p << " plane " << k;
      ASSERT_LT(out.returns_range_m[k * n + p], unambiguous) << p << " plane " << k;
    }
  }
}

TEST(RangePipeline, SingleDiracGivesItsRangeForEveryMethod) {
  // One Dirac per pixel at ranges across [0.2, 6.2] m (U = c/2f = 6.517 m): every method's first
  // return is the Dirac (seed 000 Sec. 5; naive: seed 002 Eq. 4). Tolerance 2 mm.
  for (Method method : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                        Method::pisarenko, Method::adaptive}) {
    auto frame = make_frame(4);
    const std::size_t n = std::size_t(kW) * kH;
    std::vector<double> truth(n);
    for (std::size_t p = 0; p < n; ++p) {
      truth[p] = 0.2 + 6.0 * double(p) / double(n);
      set_pixel(*frame, p, {{truth[p], 1.0}}, 0.02);
    }
    RangePipeline pipeline;
    pipeline.prepare(config_for(method), kW, kH, 4, kF);
    auto out = std::make_unique<msgs::RangeFrame>();
    auto cloud = std::make_unique<msgs::PointCloud>();
    ASSERT_TRUE(pipeline.process(*frame, *out, cloud.get()));
    expect_finite(*out, *cloud, pipeline.unambiguous_range_m());
    double worst = 0;
    for (std::size_t p = 0; p < n; ++p) {
      EXPECT_GE(out->return_count[p], 1) << core::to_string(method) << " pixel " << p;
      worst = std::max(worst, std::abs(out->range_m[p] - truth[p]));
    }
    EXPECT_LT(worst, 2e-3) << core::to_string(method);
    EXPECT_EQ(out->method, method_constant(method));
    EXPECT_EQ(out->header.stamp_capture_ns, 123456789u);
    EXPECT_EQ(out->header.sensor_id, 2u);
    EXPECT_EQ(out->header.sequence, 0u);  // the range node's own counter
    EXPECT_FLOAT_EQ(out->unambiguous_range_m, float(core::kSpeedOfLight / (2 * kF)));
  }
}

TEST(RangePipeline, TwoDiracsPisarenkoAndAdaptiveRecoverTheFirst) {
  // Direct return at 1.2 m (weight 1) and a stronger-than-threshold second path at 3.1 m (0.6):
  // naive's phase is pulled towards the second (the multipath error), Pisarenko's K-Dirac fit
  // (seed 000 Sec. 5.1) and adaptive's sparse model find the first exactly — and the second, in
  // returns_* plane 1 (Theorem 2: exact moments of K ≤ m Diracs determine them).
  auto frame = make_frame(4);
  const std::size_t n = std::size_t(kW) * kH;
  for (std::size_t p = 0; p < n; ++p) set_pixel(*frame, p, {{1.2, 1.0}, {3.1, 0.6}}, 0.01);
  auto out = std::make_unique<msgs::RangeFrame>();
  for (Method method : {Method::pisarenko, Method::adaptive, Method::two_dirac}) {
    RangePipeline pipeline;
    pipeline.prepare(config_for(method), kW, kH, 4, kF);
    ASSERT_TRUE(pipeline.process(*frame, *out, nullptr));
    for (std::size_t p = 0; p < n; p += 37) {
      EXPECT_NEAR(out->range_m[p], 1.2, 5e-3) << core::to_string(method);
      EXPECT_EQ(out->return_count[p], 2) << core::to_string(method);
      EXPECT_GT(out->indirect[p], 0.3f) << core::to_string(method);
      EXPECT_EQ(out->returns_range_m[p], out->range_m[p]) << core::to_string(method);
      EXPECT_NEAR(out->returns_weight[p], 1.0, 1e-2) << core::to_string(method);
      EXPECT_NEAR(out->returns_range_m[n + p], 3.1, 5e-3) << core::to_string(method);
      EXPECT_NEAR(out->returns_weight[n + p], 0.6, 1e-2) << core::to_string(method);
      for (std::size_t k = 2; k < msgs::Limits::MAX_RETURNS; ++k) {
        EXPECT_EQ(out->returns_range_m[k * n + p], 0.0f) << core::to_string(method);
        EXPECT_EQ(out->returns_weight[k * n + p], 0.0f) << core::to_string(method);
      }
    }
  }
  RangePipeline naive;
  naive.prepare(config_for(Method::naive), kW, kH, 4, kF);
  ASSERT_TRUE(naive.process(*frame, *out, nullptr));
  EXPECT_GT(std::abs(out->range_m[0] - 1.2), 0.1);  // the control: multipath bias
}

TEST(RangePipeline, GarbageIsFlaggedAndNeverNaN) {
  // NaN, inf, huge, negative b₀, zero and random moments: every output finite, every range in
  // [0, U), and none of these pixels reported as a valid point unless it is a real measurement.
  auto frame = make_frame(4);
  const std::size_t n = std::size_t(kW) * kH;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1e3f, 1e3f);
  const float specials[] = {std::nanf(""), INFINITY, -INFINITY, 1e38f, -1e38f, 0.0f, -1.0f};
  for (std::size_t p = 0; p < n; ++p) {
    for (std::uint32_t j = 0; j <= 4; ++j) {
      const bool special = (p + j) % 3 == 0;
      frame->moments_re[j * n + p] = special ? specials[(p * 5 + j) % 7] : u(rng);
      frame->moments_im[j * n + p] = special ? specials[(p + 3 * j) % 7] : u(rng);
    }
    frame->status[p] = std::uint8_t(PixelStatus::ok);
  }
  for (Method method : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                        Method::pisarenko, Method::adaptive}) {
    RangePipeline pipeline;
    pipeline.prepare(config_for(method, 2), kW, kH, 4, kF);
    auto out = std::make_unique<msgs::RangeFrame>();
    auto cloud = std::make_unique<msgs::PointCloud>();
    ASSERT_TRUE(pipeline.process(*frame, *out, cloud.get()));
    expect_finite(*out, *cloud, pipeline.unambiguous_range_m());
    std::uint32_t flagged = 0;
    for (std::size_t p = 0; p < n; ++p) {
      const bool has_nan = std::isnan(frame->moments_re[p]) || std::isinf(frame->moments_re[p]) ||
                           !(frame->moments_re[p] > 0);
      if (has_nan && method != Method::naive && method != Method::two_frequency &&
          method != Method::two_dirac) {
        EXPECT_EQ(cloud->valid[p], 0) << core::to_string(method) << " pixel " << p;
      }
      flagged += out->status[p] != std::uint8_t(PixelStatus::ok);
      if (cloud->valid[p] == 0) {
        EXPECT_EQ(cloud->z[p], 0.0f);
        EXPECT_EQ(cloud->confidence[p], 0.0f);
      }
    }
    EXPECT_GT(flagged, n / 3) << core::to_string(method);
  }
}

TEST(RangePipeline, IncomingStatusSurvives) {
  // The calibration stage's statuses describe the measurement: saturated, no_signal, outlier
  // and invalid_measurement stay; biased stays unless the solver has something worse.
  auto frame = make_frame(4);
  const std::size_t n = std::size_t(kW) * kH;
  for (std::size_t p = 0; p < n; ++p) set_pixel(*frame, p, {{2.0, 1.0}}, 0.02);
  const PixelStatus upstream[] = {PixelStatus::saturated, PixelStatus::no_signal,
                                  PixelStatus::outlier,   PixelStatus::invalid_measurement,
                                  PixelStatus::biased,    PixelStatus::ok};
  for (std::size_t p = 0; p < n; ++p) frame->status[p] = std::uint8_t(upstream[p % 6]);
  RangePipeline pipeline;
  pipeline.prepare(config_for(Method::adaptive), kW, kH, 4, kF);
  auto out = std::make_unique<msgs::RangeFrame>();
  auto cloud = std::make_unique<msgs::PointCloud>();
  ASSERT_TRUE(pipeline.process(*frame, *out, cloud.get()));
  for (std::size_t p = 0; p < n; ++p) {
    const PixelStatus s = upstream[p % 6];
    EXPECT_EQ(out->status[p], std::uint8_t(s)) << p;
    EXPECT_EQ(cloud->valid[p], s == PixelStatus::ok || s == PixelStatus::biased ? 1 : 0) << p;
  }
  const auto& stats = pipeline.last_statistics();
  EXPECT_EQ(stats.status_counts[std::size_t(PixelStatus::saturated)], n / 6);
  EXPECT_EQ(stats.valid_points, n / 3);
}

TEST(RangePipeline, FrontoParallelPlaneHasConstantDepth) {
  // A plane z = 2.0 m facing the camera: pixel (u, v) sees it at the radial distance
  // 2.0 / ray_z = 2.0·sqrt(((u−cx)/fx)² + ((v−cy)/fy)² + 1). The cloud must give z = 2.0 m,
  // x = 2.0 (u − cx)/fx, y = 2.0 (v − cy)/fy (REP-103: x right, y down).
  auto frame = make_frame(4);
  const Intrinsics k = intrinsics_from_fov(kW, kH, 74.0);
  for (std::uint32_t v = 0; v < kH; ++v)
    for (std::uint32_t u = 0; u < kW; ++u) {
      const double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;
      set_pixel(*frame, v * kW + u, {{2.0 * std::sqrt(x * x + y * y + 1.0), 1.0}}, 0.02);
    }
  RangePipeline pipeline;
  pipeline.prepare(config_for(Method::mese), kW, kH, 4, kF);
  auto out = std::make_unique<msgs::RangeFrame>();
  auto cloud = std::make_unique<msgs::PointCloud>();
  ASSERT_TRUE(pipeline.process(*frame, *out, cloud.get()));
  for (std::uint32_t v = 0; v < kH; ++v)
    for (std::uint32_t u = 0; u < kW; ++u) {
      const std::size_t p = v * kW + u;
      ASSERT_EQ(cloud->valid[p], 1);
      EXPECT_NEAR(cloud->z[p], 2.0, 2e-3);
      EXPECT_NEAR(cloud->x[p], 2.0 * (u - k.cx) / k.fx, 2e-3);
      EXPECT_NEAR(cloud->y[p], 2.0 * (v - k.cy) / k.fy, 2e-3);
      EXPECT_GT(cloud->intensity[p], 0.9f);
    }
  EXPECT_FLOAT_EQ(cloud->fx, float(k.fx));
  // Corner pixel: left of and above the centre → x < 0, y < 0.
  EXPECT_LT(cloud->x[0], 0.0f);
  EXPECT_LT(cloud->y[0], 0.0f);
}

TEST(RangePipeline, ConfidenceAndRangeIntervalFollowTheBounds) {
  // A sparse pixel (one Dirac, little uniform) pins the smoothed density down: high confidence,
  // narrow interval around the range; a diffuse pixel (mostly uniform) does not.
  auto frame = make_frame(4);
  const std::size_t n = std::size_t(kW) * kH;
  for (std::size_t p = 0; p < n; ++p) set_pixel(*frame, p, {{2.0, 1.0}}, p % 2 == 0 ? 0.01 : 3.0);
  RangePipeline pipeline;
  pipeline.prepare(config_for(Method::mese), kW, kH, 4, kF);
  auto out = std::make_unique<msgs::RangeFrame>();
  ASSERT_TRUE(pipeline.process(*frame, *out, nullptr));
  EXPECT_GT(out->confidence[0], out->confidence[1]);
  EXPECT_GT(out->confidence[0], 0.5f);
  EXPECT_LE(out->range_lower_m[0], out->range_m[0]);
  EXPECT_GE(out->range_upper_m[0], out->range_m[0]);
  EXPECT_LT(out->range_upper_m[0] - out->range_lower_m[0],
            out->range_upper_m[1] - out->range_lower_m[1]);
  EXPECT_LT(out->range_upper_m[0] - out->range_lower_m[0], 0.5f);
}

std::unique_ptr<msgs::MomentFrame> noisy_frame(std::uint32_t m) {
  auto frame = make_frame(m);
  const std::size_t n = std::size_t(kW) * kH;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> range(0.3, 6.0), weight(0.1, 1.0);
  std::normal_distribution<double> noise(0.0, 3e-3);
  for (std::size_t p = 0; p < n; ++p) {
    std::vector<Dirac> returns;
    for (std::size_t k = 0; k < 1 + p % 3; ++k) returns.push_back({range(rng), weight(rng)});
    set_pixel(*frame, p, returns, 0.05 * (p % 5));
    for (std::uint32_t j = 1; j <= m; ++j) {
      frame->moments_re[j * n + p] += float(noise(rng));
      frame->moments_im[j * n + p] += float(noise(rng));
    }
  }
  return frame;
}

TEST(RangePipeline, AdaptiveRoutesFullOrderSparseAndDiffusePixelsToMese) {
  // Diffuse pixels (a continuous transient: 40 equal Diracs spread over 2.0..2.6 m behind a
  // direct return at 1.5 m) with noise, biased onto the PSD boundary as the calibration does
  // (Sec. 4.3, ε = 4e-3): core model selection calls many of them sparse with K = m. The range
  // layer's adaptive must give exactly MESE's result there, and exactly the core adaptive's
  // result on the pixels it keeps (single, sparse K ≤ m − 2).
  auto frame = make_frame(4);
  const std::size_t n = std::size_t(kW) * kH;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 2e-3);
  for (std::size_t p = 0; p < n; ++p) {
    std::vector<Dirac> returns{{1.5, 1.0}};
    if (p % 2 == 0)
      for (int k = 0; k < 40; ++k) returns.push_back({2.0 + 0.015 * k, 0.02});
    else
      returns.push_back({3.5, 0.4});  // two returns: sparse K = 2
    set_pixel(*frame, p, returns, 0.0);
    std::array<core::Complex<float>, core::kMaxSize> b{};
    for (std::uint32_t j = 0; j <= 4; ++j) {
      frame->moments_re[j * n + p] += j == 0 ? 0.0f : float(noise(rng));
      frame->moments_im[j * n + p] += j == 0 ? 0.0f : float(noise(rng));
      b[j] = {frame->moments_re[j * n + p], frame->moments_im[j * n + p]};
    }
    core::bias<float>(std::span<core::Complex<float>>(b.data(), 5), 4e-3f,
                      core::BiasMode::raise_b0);
    for (std::uint32_t j = 0; j <= 4; ++j) {
      frame->moments_re[j * n + p] = b[j].real();
      frame->moments_im[j * n + p] = j == 0 ? 0.0f : b[j].imag();
    }
  }
  RangeConfig adaptive = config_for(Method::adaptive), core_policy = adaptive,
              mese = config_for(Method::mese);
  adaptive.solver.noise_sigma = core_policy.solver.noise_sigma = mese.solver.noise_sigma = 2e-3;
  core_policy.adaptive_max_sparse_returns = 4;
  RangePipeline pa, pc, pm;
  pa.prepare(adaptive, kW, kH, 4, kF);
  pc.prepare(core_policy, kW, kH, 4, kF);
  pm.prepare(mese, kW, kH, 4, kF);
  auto oa = std::make_unique<msgs::RangeFrame>(), oc = std::make_unique<msgs::RangeFrame>(),
       om = std::make_unique<msgs::RangeFrame>();
  ASSERT_TRUE(pa.process(*frame, *oa, nullptr));
  ASSERT_TRUE(pc.process(*frame, *oc, nullptr));
  ASSERT_TRUE(pm.process(*frame, *om, nullptr));
  core::ModelSelectionOptions<float> options;
  options.noise_sigma = float(2e-3 * std::numbers::sqrt2);
  std::size_t routed = 0, kept = 0, differs = 0;
  for (std::size_t p = 0; p < n; ++p) {
    std::array<core::Complex<float>, core::kMaxSize> b{};
    for (std::uint32_t j = 0; j <= 4; ++j)
      b[j] = {frame->moments_re[j * n + p], frame->moments_im[j * n + p]};
    const auto d =
        core::select_model<float>(std::span<const core::Complex<float>>(b.data(), 5), options);
    const bool to_mese =
        d.status == PixelStatus::ok && (d.model == core::SceneModel::diffuse ||
                                        (d.model == core::SceneModel::sparse && d.returns > 2));
    const msgs::RangeFrame& expected = to_mese ? *om : *oc;
    // The MESE batch groups a different set of pixels here (its Newton refinement rounds
    // differently, batch.hpp: ~1e-5 rad ≈ 1e-5 m at 23 MHz): equal to 1e-4 m / 1e-4 b₀.
    EXPECT_NEAR(oa->range_m[p], expected.range_m[p], 1e-4) << p;
    EXPECT_EQ(oa->status[p], expected.status[p]) << p;
    EXPECT_NEAR(oa->direct[p], expected.direct[p], 1e-4) << p;
    (to_mese ? routed : kept) += 1;
    differs += to_mese && std::abs(oc->range_m[p] - om->range_m[p]) > 1e-3f;
  }
  EXPECT_GT(differs, 0u);  // the control: the core's policy answers differently there
  // Both routes are exercised, and the direct return (1.5 m) is what MESE finds on the diffuse
  // pixels.
  EXPECT_GT(routed, n / 4);
  EXPECT_GT(kept, n / 4);
  for (std::size_t p = 0; p < n; p += 2) EXPECT_NEAR(oa->range_m[p], 1.5, 0.05) << p;
}

TEST(RangePipeline, ReturnPlanesFollowReturnCountAndMaxReturns) {
  // Noisy 1-, 2- and 3-return pixels: planes k < min(return_count, max_returns) hold returns in
  // ascending range (plane 0 = range_m, direct), the others up to max_returns are 0, and the
  // planes from max_returns on are not touched (not in use); planes 0..max_returns − 1 do not
  // depend on max_returns.
  const auto frame = noisy_frame(4);
  const std::size_t n = std::size_t(kW) * kH;
  for (Method method : {Method::pisarenko, Method::mese, Method::adaptive, Method::two_dirac}) {
    auto all = std::make_unique<msgs::RangeFrame>();
    auto first = std::make_unique<msgs::RangeFrame>();
    std::fill(first->returns_range_m.begin(), first->returns_range_m.end(), -5.0f);
    std::fill(first->returns_weight.begin(), first->returns_weight.end(), -5.0f);
    RangeConfig config = config_for(method);
    config.solver.noise_sigma = 3e-3 / std::sqrt(2.0);
    RangePipeline pipeline;
    pipeline.prepare(config, kW, kH, 4, kF);
    ASSERT_TRUE(pipeline.process(*frame, *all, nullptr));
    config.max_returns = 1;
    pipeline.prepare(config, kW, kH, 4, kF);
    ASSERT_TRUE(pipeline.process(*frame, *first, nullptr));
    EXPECT_EQ(first->max_returns, 1u);
    std::size_t several = 0;
    for (std::size_t p = 0; p < n; ++p) {
      const std::string where = std::string(core::to_string(method)) + " p=" + std::to_string(p);
      const std::size_t filled = std::min<std::size_t>(all->return_count[p], 4);
      several += filled > 1;
      EXPECT_EQ(all->returns_range_m[p], filled > 0 ? all->range_m[p] : 0.0f) << where;
      EXPECT_EQ(all->returns_weight[p], filled > 0 ? all->direct[p] : 0.0f) << where;
      EXPECT_EQ(first->returns_range_m[p], all->returns_range_m[p]) << where;
      EXPECT_EQ(first->returns_weight[p], all->returns_weight[p]) << where;
      for (std::size_t k = 1; k < msgs::Limits::MAX_RETURNS; ++k) {
        EXPECT_EQ(first->returns_range_m[k * n + p], -5.0f) << where;
        EXPECT_EQ(first->returns_weight[k * n + p], -5.0f) << where;
        if (k < filled) {
          EXPECT_GT(all->returns_range_m[k * n + p], all->returns_range_m[(k - 1) * n + p])
              << where << " plane " << k;
        } else {
          EXPECT_EQ(all->returns_range_m[k * n + p], 0.0f) << where << " plane " << k;
          EXPECT_EQ(all->returns_weight[k * n + p], 0.0f) << where << " plane " << k;
        }
      }
    }
    EXPECT_GT(several, n / 10) << core::to_string(method);  // the further planes were exercised
  }
}

TEST(RangePipeline, MultithreadedOutputIsBitIdentical) {
  // kW·kH = 1200 px < one tile: use a 160×120 frame (8 tiles of 2560 px; 7.5 rows each).
  for (Method method : {Method::mese, Method::adaptive, Method::pisarenko}) {
    auto frame = std::make_unique<msgs::MomentFrame>();
    frame->width = 160;
    frame->height = 120;
    frame->m = 4;
    frame->base_frequency_hz = kF;
    const auto small = noisy_frame(4);
    const std::size_t n = 160 * 120, ns = std::size_t(kW) * kH;
    for (std::uint32_t j = 0; j <= 4; ++j)
      for (std::size_t p = 0; p < n; ++p) {
        frame->moments_re[j * n + p] = small->moments_re[j * ns + p % ns];
        frame->moments_im[j * n + p] = small->moments_im[j * ns + p % ns];
      }
    for (std::size_t p = 0; p < n; ++p) frame->status[p] = 0;
    auto one = std::make_unique<msgs::RangeFrame>();
    auto many = std::make_unique<msgs::RangeFrame>();
    auto cloud_one = std::make_unique<msgs::PointCloud>();
    auto cloud_many = std::make_unique<msgs::PointCloud>();
    RangeConfig c1 = config_for(method, 1), c3 = config_for(method, 3);
    c1.intrinsics = c3.intrinsics = intrinsics_from_fov(160, 120, 74.0);
    RangePipeline p1, p3;
    p1.prepare(c1, 160, 120, 4, kF);
    p3.prepare(c3, 160, 120, 4, kF);
    EXPECT_EQ(p3.thread_count(), 3u);
    ASSERT_TRUE(p1.process(*frame, *one, cloud_one.get()));
    for (int repeat = 0; repeat < 3; ++repeat) {
      ASSERT_TRUE(p3.process(*frame, *many, cloud_many.get()));
      EXPECT_EQ(std::memcmp(one->range_m.data(), many->range_m.data(), n * 4), 0);
      EXPECT_EQ(std::memcmp(one->confidence.data(), many->confidence.data(), n * 4), 0);
      EXPECT_EQ(std::memcmp(one->range_upper_m.data(), many->range_upper_m.data(), n * 4), 0);
      EXPECT_EQ(std::memcmp(one->status.data(), many->status.data(), n), 0);
      EXPECT_EQ(std::memcmp(one->indirect.data(), many->indirect.data(), n * 4), 0);
      EXPECT_EQ(std::memcmp(one->returns_range_m.data(), many->returns_range_m.data(),
                            msgs::Limits::MAX_RETURNS * n * 4),
                0);
      EXPECT_EQ(std::memcmp(one->returns_weight.data(), many->returns_weight.data(),
                            msgs::Limits::MAX_RETURNS * n * 4),
                0);
      EXPECT_EQ(std::memcmp(cloud_one->z.data(), cloud_many->z.data(), n * 4), 0);
    }
    EXPECT_EQ(p1.last_statistics().valid_points, p3.last_statistics().valid_points);
  }
}

TEST(RangePipeline, ProcessDoesNotAllocate) {
  const auto frame = noisy_frame(4);
  auto out = std::make_unique<msgs::RangeFrame>();
  auto cloud = std::make_unique<msgs::PointCloud>();
  for (Method method : {Method::naive, Method::two_frequency, Method::two_dirac, Method::mese,
                        Method::pisarenko, Method::adaptive}) {
    RangePipeline pipeline;
    pipeline.prepare(config_for(method, 2), kW, kH, 4, kF);
    ASSERT_TRUE(pipeline.process(*frame, *out, cloud.get()));  // warm-up
    g_allocations = 0;
    g_count_allocations = true;
    const bool ok = pipeline.process(*frame, *out, cloud.get());
    g_count_allocations = false;
    EXPECT_TRUE(ok);
    EXPECT_EQ(g_allocations.load(), 0) << core::to_string(method);
  }
}

TEST(RangePipeline, MismatchedFrameIsRefusedAndPrepareValidates) {
  const auto frame = noisy_frame(4);
  RangePipeline pipeline;
  auto out = std::make_unique<msgs::RangeFrame>();
  EXPECT_FALSE(pipeline.process(*frame, *out, nullptr));  // not prepared
  pipeline.prepare(config_for(Method::mese), kW, kH, 3, kF);
  EXPECT_FALSE(pipeline.matches(*frame));
  EXPECT_FALSE(pipeline.process(*frame, *out, nullptr));
  RangeConfig bad = config_for(Method::mese);
  bad.intrinsics.fx = 0;
  EXPECT_THROW(pipeline.prepare(bad, kW, kH, 4, kF), std::invalid_argument);
  EXPECT_THROW(pipeline.prepare(config_for(Method::mese), 0, kH, 4, kF), std::invalid_argument);
  EXPECT_THROW(pipeline.prepare(config_for(Method::mese), kW, kH, 9, kF), std::invalid_argument);
  EXPECT_THROW(pipeline.prepare(config_for(Method::two_dirac), kW, kH, 3, kF),
               std::invalid_argument);
  try {
    RangeConfig r = config_for(Method::mese);
    r.max_returns = 7;
    pipeline.prepare(r, kW, kH, 4, kF);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_returns = 7"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tofpipe::range
