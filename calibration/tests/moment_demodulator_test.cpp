// Demodulation of quads into moments: the least-squares fit of (a, Re b, Im b) per frequency
// reduces to the four-bucket formula (seed 002 Eq. 3, core four_bucket_to_moment), recovers b
// from arbitrary phases, the b_0 modes (seed 000 Sec. 4.3), saturation, and clear plan errors.
#include "tofpipe/calibration/moment_demodulator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "synthetic_buckets.hpp"
#include "tofpipe/core/baselines.hpp"

namespace tofpipe::calibration {
namespace {

using testing::Cd;
using ::testing::HasSubstr;
using testing::kQuarter;

std::string plan_error(const std::vector<msgs::QuadSettings>& quads) {
  try {
    analyse_plan(quads, 4, 3);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(LeastSquaresDemodulation, FourStandardBucketsAreExactlyTheClosedForm) {
  const auto plan = analyse_plan(testing::make_plan(2, 20e6, ZerothMoment::estimated), 4, 3);
  for (std::uint32_t j = 1; j <= 2; ++j) {
    const auto& g = plan.groups[j];
    // Rows of P for ψ = 0, 90°, 180°, 270° (seed 002 Eq. 3): exactly, not approximately.
    EXPECT_EQ(g.ambient_weights, (std::vector<float>{0.25f, 0.25f, 0.25f, 0.25f}));
    EXPECT_EQ(g.real_weights, (std::vector<float>{1.0f, 0.0f, -1.0f, 0.0f}));
    EXPECT_EQ(g.imag_weights, (std::vector<float>{0.0f, -1.0f, 0.0f, 1.0f}));
  }
  // And on random raw data the demodulated moment equals core::four_bucket_to_moment bit for bit.
  auto raw = testing::make_raw();
  const auto quads = testing::make_plan(2, 20e6, ZerothMoment::estimated);
  raw->width = 4;
  raw->height = 3;
  raw->quad_count = std::uint32_t(quads.size());
  raw->saturation_level = 65535;
  std::copy(quads.begin(), quads.end(), raw->quads.begin());
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> dn(0, 4095);
  for (std::size_t i = 0; i < quads.size() * 12; ++i) raw->quad_images[i] = std::uint16_t(dn(rng));
  MomentDemodulator demodulator;
  demodulator.prepare(*raw);
  DemodulatedFrame out;
  out.allocate(4, 3, 2);
  ASSERT_EQ(demodulator.demodulate(*raw, out), DemodulationResult::ok);
  for (std::uint32_t j = 1; j <= 2; ++j)
    for (std::size_t p = 0; p < 12; ++p) {
      const auto bucket = [&](int k) {
        return float(raw->quad_images[((j - 1) * 4 + k) * 12 + p]);
      };
      const core::FourBuckets<float> q{bucket(0), bucket(1), bucket(2), bucket(3)};
      const auto b = core::four_bucket_to_moment(q);
      EXPECT_EQ(out.re[j * 12 + p], b.real());
      EXPECT_EQ(out.im[j * 12 + p], b.imag());
    }
  for (std::size_t p = 0; p < 12; ++p) EXPECT_EQ(out.re[p], 0.0f);  // estimated b_0: not here
}

TEST(LeastSquaresDemodulation, ArbitraryPhasesRecoverTheMomentExactly) {
  // Five phases per frequency, none of them the standard ones (separate sub-exposure quads).
  const std::vector<double> phases{0.3, 1.1, 2.0, 3.7, 5.2};
  const auto quads = testing::make_plan(3, 15e6, ZerothMoment::low_frequency, 0.9e6, phases);
  const auto plan = analyse_plan(quads, 4, 3);
  // Noise-free real-valued buckets i_q = a + ½Re(b e^{iψ_q}): x = P·i is (a, b) to float rounding.
  const double a = 1234.5;
  const Cd b = std::polar(2345.6, 2.2);
  for (std::uint32_t j = 0; j <= 3; ++j) {
    const auto& g = plan.groups[j];
    ASSERT_EQ(g.quads.size(), 5u);
    double fa = 0, fr = 0, fi = 0;
    for (std::size_t k = 0; k < 5; ++k) {
      const double i = a + 0.5 * (b * std::polar(1.0, phases[k])).real();
      fa += g.ambient_weights[k] * i;
      fr += g.real_weights[k] * i;
      fi += g.imag_weights[k] * i;
    }
    EXPECT_NEAR(fa, a, 1e-7 * 4000);
    EXPECT_NEAR(fr, b.real(), 1e-7 * 4000);
    EXPECT_NEAR(fi, b.imag(), 1e-7 * 4000);
  }
  // Through the raw frame (integer buckets): within the rounding of the buckets (±½ DN, ‖P‖ ≤ 2).
  testing::SyntheticScene scene(4, 3);
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    scene.returns[p] = {{1.0 + 0.7 * p, 9000.0 + 300.0 * p}};
    scene.ambient[p] = 20000 + 10 * p;  // buckets a ± |b|/2 stay inside 0..65535
  }
  auto raw = testing::make_raw();
  testing::render(scene, quads, *raw);
  MomentDemodulator demodulator;
  demodulator.prepare(*raw);
  DemodulatedFrame out;
  out.allocate(4, 3, 3);
  ASSERT_EQ(demodulator.demodulate(*raw, out), DemodulationResult::ok);
  for (std::uint32_t j = 0; j <= 3; ++j)
    for (std::size_t p = 0; p < scene.pixels(); ++p) {
      const Cd expected = scene.moment(p, plan.frequency_of(j));
      EXPECT_NEAR(out.re[j * 12 + p], expected.real(), 1.5) << "j " << j << " pixel " << p;
      EXPECT_NEAR(out.im[j * 12 + p], expected.imag(), 1.5) << "j " << j << " pixel " << p;
      EXPECT_NEAR(out.ambient[p], scene.ambient[p], 0.5);
    }
}

TEST(LeastSquaresDemodulation, EquallySpacedSubExposuresCancelHarmonics) {
  // A non-sinusoidal correlation (square-wave-like odd harmonics 3 and 5) sampled at N equally
  // spaced phases: the LS fit is the DFT bin 1, so harmonic h aliases into b only when
  // h ≡ ±1 (mod N) — the separate-quad form of harmonic cancellation (seed 000 Sec. 4.1).
  // N = 8: harmonics 3 and 5 vanish; N = 4 (standard buckets): harmonic 3 ≡ −1 aliases as
  // conj(b_3) and harmonic 5 ≡ +1 as b_5 (the classic four-bucket "wiggle").
  const Cd b = std::polar(1000.0, 0.8), b3 = std::polar(110.0, 2.4), b5 = std::polar(40.0, -1.0);
  const auto fit = [&](int n) {
    std::vector<double> phases;
    for (int k = 0; k < n; ++k) phases.push_back(2 * std::numbers::pi * k / n);
    const auto plan =
        analyse_plan(testing::make_plan(1, 20e6, ZerothMoment::estimated, 0, phases), 4, 3);
    const auto& g = plan.groups[1];
    Cd x = 0;
    for (int k = 0; k < n; ++k) {
      const double psi = phases[k];
      const double i = 300.0 + 0.5 * (b * std::polar(1.0, psi)).real() +
                       0.5 * (b3 * std::polar(1.0, 3 * psi)).real() +
                       0.5 * (b5 * std::polar(1.0, 5 * psi)).real();
      x += Cd(g.real_weights[k] * i, g.imag_weights[k] * i);
    }
    return x;
  };
  EXPECT_LT(std::abs(fit(8) - b), 1e-3);
  EXPECT_LT(std::abs(fit(4) - (b + std::conj(b3) + b5)), 1e-3);
  EXPECT_GT(std::abs(fit(4) - b), 50.0);
}

TEST(ZerothMoment, UnmodulatedIsLightOnMinusOffAndRemovesAmbient) {
  const auto quads = testing::make_plan(1, 20e6, ZerothMoment::unmodulated);
  const auto plan = analyse_plan(quads, 4, 3);
  EXPECT_EQ(plan.zeroth, ZerothMoment::unmodulated);
  EXPECT_EQ(plan.light_on_quad, 0u);
  EXPECT_EQ(plan.light_off_quad, 1u);
  testing::SyntheticScene scene(4, 3);
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    scene.returns[p] = {{2.0, 1000.0 + p}, {5.0, 300.0}};
    scene.ambient[p] = 2000.0 + 7 * p;
  }
  auto raw = testing::make_raw();
  testing::render(scene, quads, *raw);
  MomentDemodulator demodulator;
  demodulator.prepare(*raw);
  DemodulatedFrame out;
  out.allocate(4, 3, 1);
  ASSERT_EQ(demodulator.demodulate(*raw, out), DemodulationResult::ok);
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    EXPECT_EQ(out.re[p], float(1300 + p));  // b_0 = Σ w, ambient gone exactly
    EXPECT_EQ(out.im[p], 0.0f);
    EXPECT_NEAR(out.ambient[p], scene.ambient[p], 0.5);
  }
}

TEST(ZerothMoment, PlanModes) {
  EXPECT_EQ(analyse_plan(testing::make_plan(2, 20e6, ZerothMoment::low_frequency), 4, 3).zeroth,
            ZerothMoment::low_frequency);
  EXPECT_EQ(analyse_plan(testing::make_plan(2, 20e6, ZerothMoment::low_frequency), 4, 3)
                .zeroth_frequency_hz,
            0.9e6);
  EXPECT_EQ(analyse_plan(testing::make_plan(2, 20e6, ZerothMoment::estimated), 4, 3).zeroth,
            ZerothMoment::estimated);
  const auto plan = analyse_plan(testing::make_plan(3, 20e6, ZerothMoment::unmodulated), 4, 3);
  EXPECT_EQ(plan.m, 3u);
  EXPECT_DOUBLE_EQ(plan.base_frequency_hz, 20e6);
  EXPECT_DOUBLE_EQ(plan.frequency_of(3), 60e6);
}

TEST(MomentPlan, HeterodyneQuadsAreIgnored) {
  auto quads = testing::make_plan(2, 20e6, ZerothMoment::low_frequency);
  for (int k = 0; k < 4; ++k)
    quads.push_back(testing::quad(20e6, k * kQuarter, 1, 1.0f, 20e6 + 1000.0));  // f_S = f + k/T
  const auto plan = analyse_plan(quads, 4, 3);
  EXPECT_EQ(plan.ignored_quads, (std::vector<std::uint32_t>{12, 13, 14, 15}));
  EXPECT_EQ(plan.groups[1].quads.size(), 4u);
}

TEST(MomentPlan, PlansThatCannotYieldMomentsAreRejectedClearly) {
  using Z = ZerothMoment;
  // A missing harmonic.
  auto quads = testing::make_plan(3, 20e6, Z::estimated);
  quads.erase(quads.begin() + 4, quads.begin() + 8);  // drop j = 2
  EXPECT_THAT(plan_error(quads), HasSubstr("harmonic frequency_index 2 is missing"));
  // Fewer than three distinct phases.
  quads = testing::make_plan(1, 20e6, Z::estimated, 0, {0.0, kQuarter});
  EXPECT_THAT(plan_error(quads), HasSubstr("2 distinct phase(s)"));
  quads = testing::make_plan(1, 20e6, Z::estimated, 0, {0.0, kQuarter, 0.0, kQuarter});
  EXPECT_THAT(plan_error(quads), HasSubstr("4 quad(s) at 2 distinct phase(s)"));
  // Harmonic 2 not at 2f.
  quads = testing::make_plan(2, 20e6, Z::estimated);
  for (int k = 4; k < 8; ++k) quads[k].light_frequency_hz = quads[k].sensor_frequency_hz = 41e6;
  EXPECT_THAT(plan_error(quads),
              HasSubstr("frequency_index 2 is at 41000000 Hz, expected 2 × 20000000 Hz"));
  // Inconsistent frequency within one index.
  quads = testing::make_plan(1, 20e6, Z::estimated);
  quads[2].light_frequency_hz = quads[2].sensor_frequency_hz = 21e6;
  EXPECT_THAT(plan_error(quads), HasSubstr("quad 2: light_frequency_hz 21000000 differs"));
  // Exposure differs inside a group.
  quads = testing::make_plan(1, 20e6, Z::estimated);
  quads[3].exposure_s = 2e-3f;
  EXPECT_THAT(plan_error(quads), HasSubstr("quad 3: exposure_s 0.002"));
  // Broken unmodulated pair: both lit.
  quads = testing::make_plan(1, 20e6, Z::unmodulated);
  quads[1].amplitude = 1.0f;
  EXPECT_THAT(plan_error(quads), HasSubstr("one must be on (> 0) and one off (0)"));
  // Nothing but b_0.
  quads = testing::make_plan(1, 20e6, Z::low_frequency);
  quads.resize(4);
  EXPECT_THAT(plan_error(quads), HasSubstr("no harmonic quads"));
  // Out-of-range index.
  quads = testing::make_plan(1, 20e6, Z::estimated);
  quads[0].frequency_index = 9;
  EXPECT_THAT(plan_error(quads), HasSubstr("frequency_index 9 > Limits.MAX_ORDER 8"));
  // Bad size.
  EXPECT_THROW(analyse_plan(testing::make_plan(1, 20e6, Z::estimated), 641, 10),
               std::invalid_argument);
}

TEST(MomentDemodulator, SaturationMaskAndMismatches) {
  const auto quads = testing::make_plan(1, 20e6, ZerothMoment::low_frequency);
  testing::SyntheticScene scene(4, 3);
  for (std::size_t p = 0; p < scene.pixels(); ++p) {
    scene.returns[p] = {{3.0, 1000.0}};
    scene.ambient[p] = 1000.0;
  }
  scene.ambient[5] = 5000.0;  // pushes its buckets over a 12-bit ADC
  auto raw = testing::make_raw();
  testing::render(scene, quads, *raw, 0, 4095);
  MomentDemodulator demodulator;
  demodulator.prepare(*raw);
  DemodulatedFrame out;
  out.allocate(4, 3, 1);
  ASSERT_EQ(demodulator.demodulate(*raw, out), DemodulationResult::ok);
  for (std::size_t p = 0; p < scene.pixels(); ++p) EXPECT_EQ(out.saturated[p], p == 5 ? 1 : 0);

  raw->quads[2].phase_rad += 0.1;  // a different plan arrived
  EXPECT_EQ(demodulator.demodulate(*raw, out), DemodulationResult::plan_mismatch);
  raw->quads[2].phase_rad -= 0.1;
  raw->width = 3;
  EXPECT_EQ(demodulator.demodulate(*raw, out), DemodulationResult::size_mismatch);
  raw->width = 4;
  DemodulatedFrame wrong;
  wrong.allocate(4, 3, 2);
  EXPECT_EQ(demodulator.demodulate(*raw, wrong), DemodulationResult::size_mismatch);
}

// demodulate_pixels over any split of the pixels (the calibration node's row bands; here odd
// ranges that start off any vector alignment) writes the same bits as demodulate, in every
// output (moments, ambient, saturation, σ²(b_0)), for each b_0 mode.
TEST(MomentDemodulator, PixelRangesGiveTheSameBitsAsTheWholeFrame) {
  for (const auto zeroth :
       {ZerothMoment::low_frequency, ZerothMoment::unmodulated, ZerothMoment::estimated}) {
    const auto quads = testing::make_plan(3, 20e6, zeroth);
    testing::SyntheticScene scene(37, 5);
    scene.random_gains(11);
    for (std::size_t p = 0; p < scene.pixels(); ++p) {
      scene.returns[p] = {{2.0 + 0.07 * double(p), 900.0 + double(p % 13)}};
      scene.ambient[p] = 800.0 + 3.0 * double(p % 17);
    }
    scene.ambient[40] = 5000.0;  // saturated on a 12-bit ADC
    auto raw = testing::make_raw();
    testing::render(scene, quads, *raw, 0, 4095);
    MomentDemodulator demodulator;
    demodulator.prepare(*raw);
    DemodulatedFrame whole, split;
    whole.allocate(37, 5, 3);
    split.allocate(37, 5, 3);
    ASSERT_EQ(demodulator.demodulate(*raw, whole), DemodulationResult::ok);
    ASSERT_EQ(demodulator.check(*raw, split), DemodulationResult::ok);
    const std::size_t n = scene.pixels();
    for (const auto& [first, last] : std::vector<std::pair<std::size_t, std::size_t>>{
             {74, 111}, {0, 3}, {3, 74}, {111, n}})  // in any order
      demodulator.demodulate_pixels(*raw, split, first, last);
    EXPECT_EQ(split.re, whole.re);
    EXPECT_EQ(split.im, whole.im);
    EXPECT_EQ(split.ambient, whole.ambient);
    EXPECT_EQ(split.saturated, whole.saturated);
    EXPECT_EQ(split.b0_variance, whole.b0_variance);
    EXPECT_EQ(whole.saturated[40], 1);
  }
}

}  // namespace
}  // namespace tofpipe::calibration
