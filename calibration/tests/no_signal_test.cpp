// The noise-aware no-signal test (docs/calibration.md "No signal"): σ(b_0) from a pixel's own
// buckets through the sensor noise model var(q) = (q − black)/g + σ_read² agrees with the spread
// of b_0 over noisy frames (Monte Carlo, Poisson electrons + Gaussian read noise + ADC rounding),
// and the test |b_0| < 5·σ(b_0) flags dark pixels (black level + read noise only) and keeps
// pixels at b_0 SNR 10:1.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "synthetic_buckets.hpp"
#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/calibration/moment_demodulator.hpp"

namespace tofpipe::calibration {
namespace {

using core::PixelStatus;

constexpr std::uint32_t kW = 64, kH = 48;
constexpr std::size_t kN = std::size_t(kW) * kH;
constexpr std::uint32_t kM = 2;
constexpr double kBaseHz = 20e6;
// The sensor (sim::SensorSpec's defaults).
constexpr double kGain = 5.0;        // [e/DN]
constexpr double kReadNoiseE = 6.0;  // [e]
constexpr double kBlackDn = 64.0;    // [DN]

// Expected electrons of pixel p in each bucket: ambient + ½·Re(b·e^{iψ_q}) in the bucket model
// (moment_plan.hpp), b_0 = b_j = `signal_e` electrons at phase `phase` for every frequency.
struct Truth {
  std::vector<double> ambient_e = std::vector<double>(kN, 0.0);
  std::vector<double> signal_e = std::vector<double>(kN, 0.0);
  std::vector<double> phase = std::vector<double>(kN, 0.0);
};

// One noisy raw frame: Poisson electrons, Gaussian read noise, black level, rounding to DN.
void render_noisy(const Truth& t, const std::vector<msgs::QuadSettings>& quads,
                  std::mt19937_64& rng, msgs::RawFrame& raw) {
  raw.width = kW;
  raw.height = kH;
  raw.quad_count = std::uint32_t(quads.size());
  raw.saturation_level = 65535;
  std::copy(quads.begin(), quads.end(), raw.quads.begin());
  std::normal_distribution<double> read(0.0, kReadNoiseE);
  for (std::size_t q = 0; q < quads.size(); ++q)
    for (std::size_t p = 0; p < kN; ++p) {
      // Unmodulated b_0 quads (light frequency 0): on = ambient + ½ b_0, off = ambient.
      const double light = quads[q].light_frequency_hz == 0
                               ? (quads[q].amplitude > 0 ? 0.5 * t.signal_e[p] : 0.0)
                               : 0.5 * t.signal_e[p] * std::cos(t.phase[p] + quads[q].phase_rad);
      const double mean_e = t.ambient_e[p] + light;
      const double electrons =
          mean_e > 0 ? double(std::poisson_distribution<long>(mean_e)(rng)) : 0.0;
      const double dn = kBlackDn + (electrons + read(rng)) / kGain;
      raw.quad_images[q * kN + p] = std::uint16_t(std::clamp(std::round(dn), 0.0, 65535.0));
    }
}

SensorNoise sensor() {
  return {.conversion_gain_e_per_dn = float(kGain),
          .read_noise_electrons = float(kReadNoiseE),
          .black_level_dn = float(kBlackDn)};
}

// Per-quadrature σ of b_0 [DN] for b_0 of `signal_e` electrons on `ambient_e` electrons per bucket
// with the four-bucket weights (½ (wr² + wi²) = ½ per bucket): ½ Σ_q var(q).
double model_sigma(double ambient_e, double signal_e, const std::vector<double>& phases,
                   double phase) {
  double var = 0;
  for (double psi : phases)
    var += 0.5 * ((ambient_e + 0.5 * signal_e * std::cos(phase + psi)) / (kGain * kGain) +
                  (kReadNoiseE / kGain) * (kReadNoiseE / kGain));
  return std::sqrt(var);
}

// σ(b_0) the demodulator reports agrees with a Monte-Carlo estimate over noisy frames within
// 10 %, for dark, ambient-only and signal pixels, low-frequency and unmodulated b_0.
TEST(NoSignal, SigmaOfB0MatchesMonteCarlo) {
  for (ZerothMoment zeroth : {ZerothMoment::low_frequency, ZerothMoment::unmodulated}) {
    SCOPED_TRACE(std::string(to_string(zeroth)));
    const auto quads = testing::make_plan(kM, kBaseHz, zeroth);
    // Four pixel groups (rows of 12): dark, ambient only, weak and strong signal on ambient.
    const std::array<double, 4> ambient = {0.0, 4000.0, 2000.0, 20000.0};
    const std::array<double, 4> signal = {0.0, 0.0, 1500.0, 30000.0};
    Truth t;
    for (std::size_t p = 0; p < kN; ++p) {
      const std::size_t g = (p / kW) / 12;
      t.ambient_e[p] = ambient[g];
      t.signal_e[p] = signal[g];
      t.phase[p] = 0.37 * double(p % 17);
    }
    MomentDemodulator demodulator;
    demodulator.prepare(quads, kW, kH, sensor());
    DemodulatedFrame frame;
    frame.allocate(kW, kH, kM);
    auto raw = testing::make_raw();
    std::mt19937_64 rng(77);
    constexpr int kFrames = 60;
    // Per pixel: Σ b_0, Σ |b_0|², Σ reported σ².
    std::vector<std::complex<double>> sum(kN);
    std::vector<double> sum2(kN), reported(kN);
    for (int f = 0; f < kFrames; ++f) {
      render_noisy(t, quads, rng, *raw);
      ASSERT_EQ(demodulator.demodulate(*raw, frame), DemodulationResult::ok);
      for (std::size_t p = 0; p < kN; ++p) {
        const std::complex<double> b(frame.re[p], frame.im[p]);
        sum[p] += b;
        sum2[p] += std::norm(b);
        reported[p] += frame.b0_variance[p];
      }
    }
    // Unmodulated b_0 is real (one quadrature), low_frequency has two of equal variance.
    const double quadratures = zeroth == ZerothMoment::unmodulated ? 1.0 : 2.0;
    for (std::size_t g = 0; g < 4; ++g) {
      double mc = 0, model = 0;
      std::size_t count = 0;
      for (std::size_t p = g * 12 * kW; p < (g + 1) * 12 * kW; ++p, ++count) {
        const std::complex<double> mean = sum[p] / double(kFrames);
        mc += (sum2[p] / kFrames - std::norm(mean)) * kFrames / (kFrames - 1) / quadratures;
        model += reported[p] / kFrames;
      }
      const double sigma_mc = std::sqrt(mc / double(count));
      const double sigma_model = std::sqrt(model / double(count));
      std::printf("%s group %zu: sigma(b0) model %.4f DN, Monte Carlo %.4f DN (ratio %.4f)\n",
                  std::string(to_string(zeroth)).c_str(), g, sigma_model, sigma_mc,
                  sigma_model / sigma_mc);
      SCOPED_TRACE("group " + std::to_string(g));
      EXPECT_NEAR(sigma_model, sigma_mc, 0.10 * sigma_mc);
      if (zeroth == ZerothMoment::low_frequency) {
        // And the closed form of the expected electrons (no bucket noise in the estimate).
        const std::vector<double> phases = {0.0, testing::kQuarter, 2 * testing::kQuarter,
                                            3 * testing::kQuarter};
        EXPECT_NEAR(sigma_model, model_sigma(ambient[g], signal[g], phases, 0.0),
                    0.05 * sigma_model);
      }
    }
  }
}

// Status counts of `pixels` after one calibrated frame.
struct Flags {
  std::size_t no_signal = 0, pixels = 0;
};

// With the default k = 5 (and the default min_b0_signal): dark pixels (black level + read noise,
// no light at all) and ambient-only pixels are flagged no_signal in ≥ 99 %, pixels at b_0 SNR
// 10:1 (b_0 = 10·σ(b_0)) are not flagged in ≥ 99 %; N averaged takes lower σ by √N so a pixel
// at single-take SNR 4 passes with 4 takes (SNR 8).
TEST(NoSignal, DarkPixelsAreFlaggedAndTenToOneIsKept) {
  const auto quads = testing::make_plan(kM, kBaseHz, ZerothMoment::low_frequency);
  const std::vector<double> phases = {0.0, testing::kQuarter, 2 * testing::kQuarter,
                                      3 * testing::kQuarter};
  constexpr double kAmbientE = 3000.0;
  // b_0 [e] with |b_0| / σ(b_0) = snr on kAmbientE: σ depends on the signal only through the
  // mean of the buckets (the cosines cancel over the four phases), so it is model_sigma(·, 0).
  const double sigma_dn = model_sigma(kAmbientE, 0.0, phases, 0.0);
  const auto signal_for_snr = [&](double snr) { return snr * sigma_dn * kGain; };
  // Rows: 0–15 dark, 16–31 ambient only, 32–47 at SNR 10 (single take) / 4 (four takes).
  const auto run = [&](std::uint32_t takes, double snr) {
    Truth t;
    for (std::size_t p = 0; p < kN; ++p) {
      const std::size_t band = (p / kW) / 16;
      t.ambient_e[p] = band == 0 ? 0.0 : kAmbientE;
      t.signal_e[p] = band == 2 ? signal_for_snr(snr) : 0.0;
      t.phase[p] = 0.21 * double(p % 29);
    }
    MomentDemodulator plan_only;
    plan_only.prepare(quads, kW, kH);
    CalibrationTable table;
    table.allocate_for(plan_only.plan());
    std::fill(table.c_re.begin(), table.c_re.end(), 1.0f);
    table.takes = 1;
    CalibrationConfig config;  // defaults: k = 5, the sim's sensor
    config.takes = takes;
    config.conversion_gain_e_per_dn = float(kGain);
    config.read_noise_electrons = float(kReadNoiseE);
    config.black_level_dn = float(kBlackDn);
    CalibrationPipeline pipeline;
    pipeline.prepare(config, table, quads, kW, kH);
    auto raw = testing::make_raw();
    auto out = std::make_unique<msgs::MomentFrame>();
    std::mt19937_64 rng(4242 + takes);
    std::array<Flags, 3> flags{};
    for (int frame = 0; frame < 4; ++frame) {
      for (std::uint32_t k = 0; k < takes; ++k) {
        render_noisy(t, quads, rng, *raw);
        const PushResult r = pipeline.push(*raw, *out);
        EXPECT_EQ(r, k + 1 == takes ? PushResult::frame_ready : PushResult::collecting);
      }
      for (std::size_t p = 0; p < kN; ++p) {
        Flags& f = flags[(p / kW) / 16];
        ++f.pixels;
        f.no_signal += out->status[p] == std::uint8_t(PixelStatus::no_signal);
      }
    }
    return flags;
  };
  for (const auto& [takes, snr] : {std::pair{1u, 10.0}, std::pair{4u, 4.0}}) {
    SCOPED_TRACE("takes " + std::to_string(takes));
    const auto flags = run(takes, snr);
    std::printf(
        "takes %u, SNR %.0f: no_signal dark %zu / %zu, ambient %zu / %zu, signal %zu / %zu\n",
        takes, snr, flags[0].no_signal, flags[0].pixels, flags[1].no_signal, flags[1].pixels,
        flags[2].no_signal, flags[2].pixels);
    EXPECT_GE(double(flags[0].no_signal), 0.99 * double(flags[0].pixels)) << "dark";
    EXPECT_GE(double(flags[1].no_signal), 0.99 * double(flags[1].pixels)) << "ambient only";
    EXPECT_LE(double(flags[2].no_signal), 0.01 * double(flags[2].pixels)) << "b_0 SNR 10:1";
  }
  // A single take at SNR 4 is below k = 5: flagged (the test can fail the other way too).
  const auto weak = run(1, 4.0);
  std::printf("takes 1, SNR 4: no_signal signal %zu / %zu\n", weak[2].no_signal, weak[2].pixels);
  EXPECT_GE(double(weak[2].no_signal), 0.5 * double(weak[2].pixels)) << "b_0 SNR 4:1";
}

TEST(NoSignal, BadNoiseParametersAreRejectedByName) {
  const auto quads = testing::make_plan(kM, kBaseHz, ZerothMoment::low_frequency);
  MomentDemodulator demodulator;
  EXPECT_THROW(demodulator.prepare(quads, kW, kH, {.conversion_gain_e_per_dn = 0.0f}),
               std::invalid_argument);
  EXPECT_THROW(demodulator.prepare(quads, kW, kH, {.read_noise_electrons = -1.0f}),
               std::invalid_argument);
  try {
    demodulator.prepare(quads, kW, kH, {.black_level_dn = NAN});
    ADD_FAILURE() << "NaN black level accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("black_level_dn"), std::string::npos) << e.what();
  }
  CalibrationTable table;
  table.allocate_for(analyse_plan(quads, kW, kH));
  std::fill(table.c_re.begin(), table.c_re.end(), 1.0f);
  table.takes = 1;
  CalibrationConfig config;
  config.no_signal_sigmas = -1.0f;
  CalibrationPipeline pipeline;
  try {
    pipeline.prepare(config, table, quads, kW, kH);
    ADD_FAILURE() << "negative no_signal_sigmas accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no_signal_sigmas"), std::string::npos) << e.what();
  }
  config.no_signal_sigmas = 5.0f;
  config.conversion_gain_e_per_dn = -5.0f;
  try {
    pipeline.prepare(config, table, quads, kW, kH);
    ADD_FAILURE() << "negative gain accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("conversion_gain_e_per_dn"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tofpipe::calibration
