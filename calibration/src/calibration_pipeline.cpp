#include "tofpipe/calibration/calibration_pipeline.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::calibration {
namespace {

using core::PixelStatus;
using Cf = core::Complex<float>;

constexpr std::uint8_t code(PixelStatus s) {
  return std::uint8_t(s);
}

bool finite(Cf c) noexcept {
  return std::isfinite(c.real()) && std::isfinite(c.imag());
}

}  // namespace

void CalibrationPipeline::prepare(const CalibrationConfig& config, CalibrationTable table,
                                  std::span<const msgs::QuadSettings> quads, std::uint32_t width,
                                  std::uint32_t height) {
  prepared_ = false;
  if (config.takes < 1 || config.takes > kMaxTakes)
    throw std::invalid_argument(
        fmt::format("calibration: takes {} outside 1..{}", config.takes, kMaxTakes));
  if (!(config.smoothing_sigma_px >= 0.0f) || config.smoothing_sigma_px > 16.0f)
    throw std::invalid_argument(fmt::format(
        "calibration: smoothing_sigma_px {} outside [0, 16] (0 = off)", config.smoothing_sigma_px));
  if (!(config.relative_bias > 0.0f && config.relative_bias < 1.0f))
    throw std::invalid_argument(
        fmt::format("calibration: relative_bias {} outside (0, 1)", config.relative_bias));
  if (!(config.min_b0_signal >= 0.0f) || !std::isfinite(config.min_b0_signal))
    throw std::invalid_argument(
        fmt::format("calibration: min_b0_signal {} must be finite and >= 0", config.min_b0_signal));

  demodulator_.prepare(quads, width, height);
  const MomentPlan& p = demodulator_.plan();
  if (config.m > p.m)
    throw std::invalid_argument(fmt::format(
        "calibration: m {} but the capture plan measures only {} harmonics", config.m, p.m));
  const bool estimated = config.b0 == B0Mode::estimated;
  if (!estimated && p.zeroth == ZerothMoment::estimated)
    throw std::invalid_argument(
        "calibration: b0 mode 'measured' but the capture plan has no frequency_index-0 quads "
        "(set b0 mode 'estimated' or capture b0)");
  table.check_compatible(p, estimated);
  const TableReport report = table.validate();
  if (!report.ok)
    throw std::invalid_argument(fmt::format("{}: {}",
                                            table.source.empty()
                                                ? std::string("calibration table")
                                                : "calibration table '" + table.source + "'",
                                            report.summary()));

  config_ = config;
  table_ = std::move(table);
  m_ = config.m == 0 ? p.m : config.m;
  averager_.prepare(width, height, p.m, config.averaging);
  takes_.resize(config.takes);
  for (auto& t : takes_) t.allocate(width, height, p.m);
  mean_.allocate(width, height, p.m);
  const std::size_t n = p.pixel_count();
  inverse_re_.assign((m_ + 1) * n, 0.0f);
  inverse_im_.assign((m_ + 1) * n, 0.0f);
  for (std::size_t px = 0; px < n; ++px) {
    inverse_re_[px] = float(1.0 / std::abs(std::complex<double>(table_.factor(0, px))));
    for (std::uint32_t j = 1; j <= m_; ++j) {
      const std::complex<double> inverse = 1.0 / std::complex<double>(table_.factor(j, px));
      inverse_re_[j * n + px] = float(inverse.real());
      inverse_im_[j * n + px] = float(inverse.imag());
    }
  }
  status_.assign(n, 0);
  valid_.assign(n, 0);
  if (config.smoothing_sigma_px > 0) smoother_.prepare(width, height, config.smoothing_sigma_px);
  bias_pixels_.assign(kBiasTile, {});
  bias_results_.assign(kBiasTile, {});
  bias_index_.assign(kBiasTile, 0);
  collected_ = 0;
  output_sequence_ = 0;
  statistics_ = {};
  prepared_ = true;
}

PushResult CalibrationPipeline::push(const msgs::RawFrame& raw, msgs::MomentFrame& out) noexcept {
  if (!prepared_) return PushResult::size_mismatch;
  switch (demodulator_.demodulate(raw, takes_[collected_])) {
    case DemodulationResult::ok:
      break;
    case DemodulationResult::size_mismatch:
      return PushResult::size_mismatch;
    case DemodulationResult::plan_mismatch:
      return PushResult::plan_mismatch;
  }
  if (collected_ == 0) first_header_ = raw.header;
  if (++collected_ < config_.takes) return PushResult::collecting;
  collected_ = 0;
  calibrate(out);
  return PushResult::frame_ready;
}

void CalibrationPipeline::calibrate(msgs::MomentFrame& out) noexcept {
  const MomentPlan& p = demodulator_.plan();
  const std::size_t n = p.pixel_count();
  const bool estimated = config_.b0 == B0Mode::estimated;
  statistics_ = {};
  averager_.average(takes_, mean_, statistics_.rejection);
  const bool all_rejected = statistics_.rejection.all_rejected();

  out.header = first_header_;
  out.header.sequence = output_sequence_++;
  out.width = p.width;
  out.height = p.height;
  out.m = m_;
  out.b0_source = estimated ? msgs::MomentFrame::B0_ESTIMATED : msgs::MomentFrame::B0_MEASURED;
  out.base_frequency_hz = p.base_frequency_hz;
  float* re = out.moments_re.data();
  float* im = out.moments_im.data();

  // Steps 3 and status of the raw data: divide by the table.
  for (std::size_t px = 0; px < n; ++px) {
    std::uint8_t st = code(PixelStatus::ok);
    if (all_rejected) {
      st = code(PixelStatus::outlier);
    } else if (mean_.saturated[px]) {
      st = code(PixelStatus::saturated);
    }
    bool ok_values = true;
    if (estimated) {
      re[px] = 0;
    } else {
      const float b0 =
          std::sqrt(mean_.re[px] * mean_.re[px] + mean_.im[px] * mean_.im[px]) * inverse_re_[px];
      re[px] = b0;
      ok_values &= std::isfinite(b0);
    }
    im[px] = 0;
    for (std::uint32_t j = 1; j <= m_; ++j) {
      // b_j / c_j as b_j · (1/c_j), written out (std::complex division is the slow, inf-aware one).
      const float br = mean_.re[j * n + px], bi = mean_.im[j * n + px];
      const float cr = inverse_re_[j * n + px], ci = inverse_im_[j * n + px];
      const float out_re = br * cr - bi * ci, out_im = br * ci + bi * cr;
      re[j * n + px] = out_re;
      im[j * n + px] = out_im;
      ok_values &= std::isfinite(out_re) && std::isfinite(out_im);
    }
    if (all_rejected || !ok_values) {
      for (std::uint32_t j = 0; j <= m_; ++j) re[j * n + px] = im[j * n + px] = 0;
      if (!all_rejected) st = code(PixelStatus::invalid_measurement);
    }
    status_[px] = st;
    valid_[px] = st == code(PixelStatus::ok);
  }

  // Step 4: smoothing over the valid pixels (b_0 too when it was measured).
  if (config_.smoothing_sigma_px > 0 && !all_rejected) {
    smoother_.set_mask(valid_);
    for (std::uint32_t j = estimated ? 1 : 0; j <= m_; ++j) {
      smoother_.smooth({re + j * n, n});
      if (j > 0) smoother_.smooth({im + j * n, n});
    }
  }

  // Steps 5–6: estimate b_0, no-signal test, biasing in tiles.
  const int m = int(m_);
  std::size_t tile = 0;
  const auto flush = [&]() noexcept {
    if (tile == 0) return;
    const std::span<std::array<Cf, core::kMaxSize>> pixels(bias_pixels_.data(), tile);
    const std::span<core::BiasResult<float>> results(bias_results_.data(), tile);
    core::bias_batch(m, pixels, config_.relative_bias, config_.bias_mode, results);
    for (std::size_t i = 0; i < tile; ++i) {
      const std::uint32_t px = bias_index_[i];
      bool ok_values = true;
      for (int j = 0; j <= m; ++j) ok_values &= finite(pixels[i][j]);
      if (!ok_values) {
        status_[px] = code(PixelStatus::invalid_measurement);
        for (int j = 0; j <= m; ++j) re[j * n + px] = im[j * n + px] = 0;
        continue;
      }
      if (results[i].changed) {
        status_[px] = code(PixelStatus::biased);
        for (int j = 0; j <= m; ++j) {
          re[j * n + px] = pixels[i][j].real();
          im[j * n + px] = j == 0 ? 0.0f : pixels[i][j].imag();
        }
      }
    }
    tile = 0;
  };
  for (std::size_t px = 0; px < n; ++px) {
    if (status_[px] != code(PixelStatus::ok)) continue;
    std::array<Cf, core::kMaxSize> b{};
    for (int j = 0; j <= m; ++j) b[j] = Cf(re[j * n + px], im[j * n + px]);
    if (estimated) {
      re[px] = core::estimate_b0<float>(std::span(b.data(), m + 1), config_.relative_bias);
      b[0] = re[px];
    }
    if (!(re[px] > config_.min_b0_signal) || !std::isfinite(re[px])) {
      status_[px] = code(PixelStatus::no_signal);
      if (!std::isfinite(re[px])) re[px] = 0;
      continue;
    }
    if (config_.apply_bias) {
      bias_pixels_[tile] = b;
      bias_index_[tile] = std::uint32_t(px);
      if (++tile == kBiasTile) flush();
    } else {
      // Prop. 1 without repair: indefinite beyond rounding → invalid_measurement.
      const auto eig = core::min_eigen<float>(std::span<const Cf>(b.data(), m + 1));
      if (!(eig.lambda >= -1e-5f * eig.scale)) status_[px] = code(PixelStatus::invalid_measurement);
    }
  }
  flush();

  // Step 7: the output statuses and the last NaN guard.
  for (std::size_t px = 0; px < n; ++px) {
    bool ok_values = true;
    for (std::uint32_t j = 0; j <= m_; ++j)
      ok_values &= std::isfinite(re[j * n + px]) && std::isfinite(im[j * n + px]);
    if (!ok_values) {
      for (std::uint32_t j = 0; j <= m_; ++j) re[j * n + px] = im[j * n + px] = 0;
      status_[px] = code(PixelStatus::invalid_measurement);
    }
    out.status[px] = status_[px];
    ++statistics_.status_counts[status_[px]];
  }
}

}  // namespace tofpipe::calibration
