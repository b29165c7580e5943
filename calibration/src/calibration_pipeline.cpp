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

/// Band b of `bands` of the frame (BandPool's row split): rows [y0, y1), pixels [first, last).
struct BandRows {
  std::uint32_t y0, y1;
  std::size_t first, last;
  std::size_t count() const noexcept { return last - first; }
};

BandRows band_rows(const MomentPlan& plan, std::uint32_t band, std::uint32_t bands) noexcept {
  const std::uint32_t y0 = BandPool::band_begin(plan.height, band, bands);
  const std::uint32_t y1 = BandPool::band_begin(plan.height, band + 1, bands);
  return {y0, y1, std::size_t(y0) * plan.width, std::size_t(y1) * plan.width};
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
  if (config.threads < 1 || config.threads > kMaxThreads)
    throw std::invalid_argument(
        fmt::format("calibration: threads {} outside 1..{}", config.threads, kMaxThreads));
  if (!(config.min_b0_signal >= 0.0f) || !std::isfinite(config.min_b0_signal))
    throw std::invalid_argument(
        fmt::format("calibration: min_b0_signal {} must be finite and >= 0", config.min_b0_signal));

  if (!(config.no_signal_sigmas >= 0.0f) || !std::isfinite(config.no_signal_sigmas))
    throw std::invalid_argument(
        fmt::format("calibration: no_signal_sigmas {} must be finite and >= 0 (0 = off)",
                    config.no_signal_sigmas));
  // The noise fields are checked by the demodulator (message names the field and value).
  demodulator_.prepare(quads, width, height,
                       SensorNoise{.conversion_gain_e_per_dn = config.conversion_gain_e_per_dn,
                                   .read_noise_electrons = config.read_noise_electrons,
                                   .black_level_dn = config.black_level_dn});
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
  weak_.assign(n, 0);
  check_.assign(n, 0.0f);
  const std::uint32_t bands = std::min(config.threads, height);
  // Slots 2j (Re b_j) and 2j + 1 (Im b_j) of the smoother's row pass (slot 1 stays unused).
  if (config.smoothing_sigma_px > 0)
    smoother_.prepare(width, height, config.smoothing_sigma_px, 2 * (m_ + 1), bands);
  bias_blocks_.assign(bands, FastBiasBlock{});
  band_counts_.assign(bands, {});
  band_votes_.assign(bands, {});
  pool_.reset();
  if (bands > 1) pool_ = std::make_unique<BandPool>(bands);
  collected_ = 0;
  output_sequence_ = 0;
  statistics_ = {};
  prepared_ = true;
}

PushResult CalibrationPipeline::push(const msgs::RawFrame& raw, msgs::MomentFrame& out) noexcept {
  if (!prepared_) return PushResult::size_mismatch;
  switch (demodulator_.check(raw, takes_[collected_])) {
    case DemodulationResult::ok:
      break;
    case DemodulationResult::size_mismatch:
      return PushResult::size_mismatch;
    case DemodulationResult::plan_mismatch:
      return PushResult::plan_mismatch;
  }
  if (collected_ == 0) first_header_ = raw.header;
  raw_ = &raw;  // read by the band tasks of this call only
  if (config_.takes > 1) {
    // Every take is demodulated in bands as it arrives; with the last one each band also casts
    // its pixels' outlier votes (they need every take of the band's own pixels only).
    run_bands([](void* self, std::uint32_t band, std::uint32_t bands) noexcept {
      static_cast<CalibrationPipeline*>(self)->demodulate_band(band, bands);
    });
    if (++collected_ < config_.takes) return PushResult::collecting;
  }
  // One take: its demodulation runs in calibrate's first band pass (one hand-over fewer).
  collected_ = 0;
  calibrate(out);
  return PushResult::frame_ready;
}

void CalibrationPipeline::run_bands(BandPool::Task task) noexcept {
  if (pool_)
    pool_->run(task, this);
  else
    task(this, 0, 1);
}

void CalibrationPipeline::demodulate_band(std::uint32_t band, std::uint32_t bands) noexcept {
  const MomentPlan& p = demodulator_.plan();
  const auto [y0, y1, first, last] = band_rows(p, band, bands);
  demodulator_.demodulate_pixels(*raw_, takes_[collected_], first, last);
  if (collected_ + 1 == config_.takes) {
    band_votes_[band] = {};
    averager_.vote(takes_, first, last, band_votes_[band]);
  }
}

void CalibrationPipeline::calibrate(msgs::MomentFrame& out) noexcept {
  const MomentPlan& p = demodulator_.plan();
  const bool estimated = config_.b0 == B0Mode::estimated;
  statistics_ = {};
  // One take: nothing to reject or average (TakeAverager would copy it); use it in place (it is
  // demodulated in calibrate_band). More takes: the rejection is one decision from the votes of
  // every band (demodulate_band), the mean is taken in calibrate_band.
  mean_in_ = &takes_[0];
  if (config_.takes > 1) {
    TakeAverager::Votes votes;
    for (const auto& v : band_votes_) {
      votes.voting += v.voting;
      for (std::size_t t = 0; t < votes.outlier.size(); ++t) votes.outlier[t] += v.outlier[t];
    }
    averager_.decide(config_.takes, votes, statistics_.rejection);
    mean_in_ = &mean_;
  } else {
    statistics_.rejection = TakeRejection{};
    statistics_.rejection.takes = 1;
  }
  all_rejected_ = statistics_.rejection.all_rejected();
  // σ²(b_0) of the mean of several takes is summed in calibrate_band into mean_.b0_variance.
  variance_ = config_.takes > 1 && !estimated && !all_rejected_ ? mean_.b0_variance.data()
                                                                : takes_[0].b0_variance.data();
  smoothing_ = config_.smoothing_sigma_px > 0 && !all_rejected_;

  out.header = first_header_;
  out.header.sequence = output_sequence_++;
  out.width = p.width;
  out.height = p.height;
  out.m = m_;
  out.b0_source = estimated ? msgs::MomentFrame::B0_ESTIMATED : msgs::MomentFrame::B0_MEASURED;
  out.base_frequency_hz = p.base_frequency_hz;
  out_ = &out;

  // Row bands (BandPool: band 0 here, the others on the workers). The smoothing's column pass
  // reads the row pass of the neighbouring bands' rows, so with smoothing the frame takes two
  // runs (the pool's return is the barrier between them), without it one.
  if (smoothing_) {
    run_bands([](void* self, std::uint32_t band, std::uint32_t bands) noexcept {
      static_cast<CalibrationPipeline*>(self)->calibrate_band(band, bands);
    });
    run_bands([](void* self, std::uint32_t band, std::uint32_t bands) noexcept {
      static_cast<CalibrationPipeline*>(self)->finish_band(band, bands);
    });
  } else {
    run_bands([](void* self, std::uint32_t band, std::uint32_t bands) noexcept {
      auto* pipeline = static_cast<CalibrationPipeline*>(self);
      pipeline->calibrate_band(band, bands);
      pipeline->finish_band(band, bands);
    });
  }
  for (const auto& counts : band_counts_)
    for (std::size_t s = 0; s < counts.size(); ++s) statistics_.status_counts[s] += counts[s];
}

void CalibrationPipeline::calibrate_band(std::uint32_t band, std::uint32_t bands) noexcept {
  const MomentPlan& p = demodulator_.plan();
  const std::size_t n = p.pixel_count();
  const BandRows rows = band_rows(p, band, bands);
  const auto [y0, y1, first, last] = rows;
  // Every pointer below starts at the band's first pixel; the loops run over its `count` pixels.
  const std::size_t count = rows.count();
  const bool estimated = config_.b0 == B0Mode::estimated;
  const bool all_rejected = all_rejected_;
  if (config_.takes == 1)
    demodulator_.demodulate_pixels(*raw_, takes_[0], first, first + count);
  else
    averager_.mean(takes_, statistics_.rejection, mean_, first, first + count);

  // σ²(b_0) of the mean over the K kept takes: Σ_t σ_t² / K² (the takes' noise is independent).
  if (config_.takes > 1 && !estimated && !all_rejected) {
    float* v = mean_.b0_variance.data() + first;
    std::fill_n(v, count, 0.0f);
    std::uint32_t kept = 0;
    for (std::uint32_t t = 0; t < config_.takes; ++t) {
      if (statistics_.rejection.rejected[t]) continue;
      ++kept;
      const float* vt = takes_[t].b0_variance.data() + first;
      for (std::size_t px = 0; px < count; ++px) v[px] += vt[px];
    }
    const float scale = 1.0f / (float(kept) * float(kept));
    for (std::size_t px = 0; px < count; ++px) v[px] *= scale;
  }

  float* re = out_->moments_re.data() + first;  // plane j at re + j·n
  float* im = out_->moments_im.data() + first;
  std::uint8_t* status = status_.data() + first;
  std::uint8_t* valid = valid_.data() + first;
  std::uint8_t* weak = weak_.data() + first;
  // check[px] = Σ (v − v) over the pixel's moments: 0 if all are finite, NaN otherwise (inf − inf
  // and NaN − NaN are NaN). Pure float, so the loops vectorise (isfinite does not).
  float* check = check_.data() + first;
  const float* mre = mean_in_->re.data() + first;
  const float* mim = mean_in_->im.data() + first;
  const std::uint8_t* saturated = mean_in_->saturated.data() + first;

  // Step 3: divide by the table, plane by plane (each loop vectorises over pixels).
  if (estimated) {
    std::fill_n(re, count, 0.0f);
    std::fill_n(check, count, 0.0f);
  } else {
    // The no-signal test in the same pass: |b_0| < k·σ(b_0), compared before the division by
    // |c_0| (which scales both sides alike) and squared (no square root of the variance).
    const float* inverse0 = inverse_re_.data() + first;
    const float* variance = variance_ + first;
    const float k2 = config_.no_signal_sigmas * config_.no_signal_sigmas;
    for (std::size_t px = 0; px < count; ++px) {
      const float magnitude2 = mre[px] * mre[px] + mim[px] * mim[px];
      const float b0 = std::sqrt(magnitude2) * inverse0[px];
      re[px] = b0;
      check[px] = b0 - b0;
      weak[px] = std::uint8_t(magnitude2 < k2 * variance[px]);
    }
  }
  std::fill_n(im, count, 0.0f);
  for (std::uint32_t j = 1; j <= m_; ++j) {
    // b_j / c_j as b_j · (1/c_j), written out (std::complex division is the slow, inf-aware one).
    const float* br = mre + j * n;
    const float* bi = mim + j * n;
    const float* cr = inverse_re_.data() + j * n + first;
    const float* ci = inverse_im_.data() + j * n + first;
    float* ore = re + j * n;
    float* oim = im + j * n;
    for (std::size_t px = 0; px < count; ++px) {
      const float out_re = br[px] * cr[px] - bi[px] * ci[px];
      const float out_im = br[px] * ci[px] + bi[px] * cr[px];
      ore[px] = out_re;
      oim[px] = out_im;
      check[px] += (out_re - out_re) + (out_im - out_im);
    }
  }
  std::uint32_t zeroed = 0;  // pixels whose moments are written as 0 (non-finite or outlier)
  for (std::size_t px = 0; px < count; ++px) {
    const bool bad = !(check[px] == 0.0f);
    std::uint8_t st = code(PixelStatus::ok);
    if (all_rejected)
      st = code(PixelStatus::outlier);
    else if (bad)
      st = code(PixelStatus::invalid_measurement);
    else if (saturated[px])
      st = code(PixelStatus::saturated);
    else if (!estimated && weak[px])
      st = code(PixelStatus::no_signal);
    zeroed += std::uint32_t(all_rejected || bad);
    status[px] = st;
    valid[px] = st == code(PixelStatus::ok);
  }
  if (zeroed > 0)
    for (std::size_t px = 0; px < count; ++px)
      if (all_rejected || !(check[px] == 0.0f))
        for (std::uint32_t j = 0; j <= m_; ++j) re[j * n + px] = im[j * n + px] = 0;

  // Step 4, pass 1: the smoothing's row pass of the band's rows, over the valid pixels (b_0 too
  // when it was measured).
  if (smoothing_) {
    smoother_.mask_rows(valid_.data(), y0, y1);
    for (std::uint32_t j = estimated ? 1 : 0; j <= m_; ++j) {
      smoother_.plane_rows(2 * j, out_->moments_re.data() + j * n, y0, y1, band);
      if (j > 0) smoother_.plane_rows(2 * j + 1, out_->moments_im.data() + j * n, y0, y1, band);
    }
  }
}

void CalibrationPipeline::finish_band(std::uint32_t band, std::uint32_t bands) noexcept {
  const MomentPlan& p = demodulator_.plan();
  const std::size_t n = p.pixel_count();
  const BandRows rows = band_rows(p, band, bands);
  const auto [y0, y1, first, last] = rows;
  const std::size_t count = rows.count();
  const bool estimated = config_.b0 == B0Mode::estimated;
  float* re_planes = out_->moments_re.data();
  float* im_planes = out_->moments_im.data();

  // Step 4, pass 2: the column pass (reads the neighbouring bands' row passes of up to r rows).
  if (smoothing_) {
    smoother_.normaliser_rows(y0, y1);
    for (std::uint32_t j = estimated ? 1 : 0; j <= m_; ++j) {
      smoother_.finish_rows(2 * j, re_planes + j * n, y0, y1, band);
      if (j > 0) smoother_.finish_rows(2 * j + 1, im_planes + j * n, y0, y1, band);
    }
  }

  // Steps 5–6: every pixel's result depends on that pixel only (fast_bias lanes are
  // independent).
  bias_band(band, bands);

  // Step 7: the output statuses and the last NaN guard (smoothing and biasing of finite values
  // stay finite; this catches overflow).
  float* re = re_planes + first;
  float* im = im_planes + first;
  float* check = check_.data() + first;
  std::uint8_t* status = status_.data() + first;
  std::uint8_t* out_status = out_->status.data() + first;
  std::fill_n(check, count, 0.0f);
  for (std::uint32_t j = 0; j <= m_; ++j) {
    const float* r = re + j * n;
    const float* i = im + j * n;
    for (std::size_t px = 0; px < count; ++px) check[px] += (r[px] - r[px]) + (i[px] - i[px]);
  }
  auto& counts = band_counts_[band];
  counts.fill(0);
  for (std::size_t px = 0; px < count; ++px) {
    if (!(check[px] == 0.0f)) {
      for (std::uint32_t j = 0; j <= m_; ++j) re[j * n + px] = im[j * n + px] = 0;
      status[px] = code(PixelStatus::invalid_measurement);
    }
    out_status[px] = status[px];
    ++counts[status[px]];
  }
}

void CalibrationPipeline::bias_band(std::uint32_t band, std::uint32_t bands) noexcept {
  const MomentPlan& p = demodulator_.plan();
  const std::size_t n = p.pixel_count();
  const bool estimated = config_.b0 == B0Mode::estimated;
  float* re = out_->moments_re.data();
  float* im = out_->moments_im.data();
  std::uint8_t* status = status_.data();
  const auto [y0, y1, first, last] = band_rows(p, band, bands);
  // Steps 5–6: estimate b_0, no-signal test, biasing of 16 consecutive pixels at a time: the
  // block is loaded from the planes as it is (vector copies), the lanes of eligible pixels are
  // biased, and the block is written back whole (fast_bias_lanes leaves the other lanes as
  // they were; Im b_0 is 0 in the plane already).
  const int m = int(m_);
  const FastBiasParams bias_params{.relative_epsilon = config_.relative_bias,
                                   .mode = config_.bias_mode};
  FastBiasBlock& block = bias_blocks_[band];
  for (std::size_t group = first; group < last; group += kFastBiasLanes) {
    const std::size_t count = std::min<std::size_t>(kFastBiasLanes, last - group);
    std::uint32_t mask = 0;
    for (std::size_t l = 0; l < count; ++l) {
      const std::size_t px = group + l;
      if (status[px] != code(PixelStatus::ok)) continue;
      if (estimated) {
        std::array<Cf, core::kMaxSize> b{};
        for (int j = 0; j <= m; ++j) b[j] = Cf(re[j * n + px], im[j * n + px]);
        re[px] = core::estimate_b0<float>(std::span(b.data(), m + 1), config_.relative_bias);
      }
      const float b0 = re[px];
      if (!(b0 > config_.min_b0_signal) || !std::isfinite(b0)) {
        status[px] = code(PixelStatus::no_signal);
        if (!std::isfinite(b0)) re[px] = 0;
        continue;
      }
      if (config_.apply_bias) {
        mask |= 1u << l;
      } else {
        // Prop. 1 without repair: indefinite beyond rounding → invalid_measurement.
        std::array<Cf, core::kMaxSize> b{};
        for (int j = 0; j <= m; ++j) b[j] = Cf(re[j * n + px], im[j * n + px]);
        const auto eig = core::min_eigen<float>(std::span<const Cf>(b.data(), m + 1));
        if (!(eig.lambda >= -1e-5f * eig.scale))
          status[px] = code(PixelStatus::invalid_measurement);
      }
    }
    if (mask == 0) continue;
    for (int j = 0; j <= m; ++j) {
      std::copy_n(re + j * n + group, count, block.re[j].data());
      std::copy_n(im + j * n + group, count, block.im[j].data());
    }
    const FastBiasLanes r = fast_bias_lanes(m, block, mask, bias_params);
    if (r.changed == 0) continue;
    for (int j = 0; j <= m; ++j) {
      std::copy_n(block.re[j].data(), count, re + j * n + group);
      if (j > 0) std::copy_n(block.im[j].data(), count, im + j * n + group);
    }
    for (std::size_t l = 0; l < count; ++l)
      if (r.changed >> l & 1u) status[group + l] = code(PixelStatus::biased);
  }
}

}  // namespace tofpipe::calibration
