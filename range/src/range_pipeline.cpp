#include "tofpipe/range/range_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/error_bounds.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::range {
namespace {

using core::PixelStatus;
using msgs::Limits;

// The solver's planes are the RangeFrame's returns_* planes one to one.
static_assert(core::kMaxReturns == int(Limits::MAX_RETURNS));

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& why) {
  throw std::invalid_argument("range pipeline: " + field + " = " + value + ": " + why);
}

std::string number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

// Statuses of the calibration stage that describe the measurement itself and must survive the
// range stage (the solver, given zeros or a clipped bucket, would call them something else).
bool upstream_status_wins(std::uint8_t s) noexcept {
  return s == std::uint8_t(PixelStatus::saturated) || s == std::uint8_t(PixelStatus::no_signal) ||
         s == std::uint8_t(PixelStatus::outlier) ||
         s == std::uint8_t(PixelStatus::invalid_measurement);
}

bool is_valid_point(std::uint8_t s) noexcept {
  return s == std::uint8_t(PixelStatus::ok) || s == std::uint8_t(PixelStatus::biased) ||
         s == std::uint8_t(PixelStatus::merged_returns);
}

float finite_or_zero(float v) noexcept {
  return std::isfinite(v) ? v : 0.0f;
}

}  // namespace

Intrinsics intrinsics_from_fov(std::uint32_t width, std::uint32_t height, double fov_deg) {
  if (!(fov_deg > 0.0 && fov_deg < 180.0)) fail("fov_deg", number(fov_deg), "must lie in (0, 180)");
  const double f = 0.5 * double(width) / std::tan(0.5 * fov_deg * std::numbers::pi / 180.0);
  return {f, f, 0.5 * (double(width) - 1.0), 0.5 * (double(height) - 1.0)};
}

std::uint8_t method_constant(core::Method method) noexcept {
  switch (method) {
    case core::Method::naive:
      return msgs::RangeFrame::METHOD_FOUR_BUCKET;
    case core::Method::two_frequency:
      return msgs::RangeFrame::METHOD_TWO_FREQUENCY;
    case core::Method::two_dirac:
      return msgs::RangeFrame::METHOD_TWO_DIRAC;
    case core::Method::mese:
      return msgs::RangeFrame::METHOD_MESE;
    case core::Method::pisarenko:
      return msgs::RangeFrame::METHOD_PISARENKO;
    case core::Method::adaptive:
      return msgs::RangeFrame::METHOD_ADAPTIVE;
  }
  return msgs::RangeFrame::METHOD_ADAPTIVE;
}

RangePipeline::~RangePipeline() {
  stop_workers();
}

void RangePipeline::stop_workers() noexcept {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
  stopping_ = false;
}

void RangePipeline::prepare(const RangeConfig& config, std::uint32_t width, std::uint32_t height,
                            std::uint32_t m, double base_frequency_hz) {
  stop_workers();
  prepared_ = false;
  if (width == 0 || width > Limits::MAX_WIDTH)
    fail("width", std::to_string(width), "must lie in 1.." + std::to_string(Limits::MAX_WIDTH));
  if (height == 0 || height > Limits::MAX_HEIGHT)
    fail("height", std::to_string(height), "must lie in 1.." + std::to_string(Limits::MAX_HEIGHT));
  if (m == 0 || m > Limits::MAX_ORDER)
    fail("m", std::to_string(m), "must lie in 1.." + std::to_string(Limits::MAX_ORDER));
  if (!(base_frequency_hz > 0.0) || !std::isfinite(base_frequency_hz))
    fail("base_frequency_hz", number(base_frequency_hz), "must be > 0");
  if (config.max_returns == 0 || config.max_returns > Limits::MAX_RETURNS)
    fail("max_returns", std::to_string(config.max_returns),
         "must lie in 1.." + std::to_string(Limits::MAX_RETURNS));
  const Intrinsics& k = config.intrinsics;
  if (!(k.fx > 0.0) || !std::isfinite(k.fx)) fail("intrinsics.fx", number(k.fx), "must be > 0");
  if (!(k.fy > 0.0) || !std::isfinite(k.fy)) fail("intrinsics.fy", number(k.fy), "must be > 0");
  if (!std::isfinite(k.cx)) fail("intrinsics.cx", number(k.cx), "must be finite");
  if (!std::isfinite(k.cy)) fail("intrinsics.cy", number(k.cy), "must be finite");
  if (config.threads > 256)
    fail("threads", std::to_string(config.threads), "must lie in 0..256 (0 = all cores)");

  config_ = config;
  core::BatchParams params = config.solver;
  params.method = config.method;
  params.m = int(m);
  params.base_frequency_hz = base_frequency_hz;
  params.compute_confidence = config.compute_confidence;
  params.adaptive_max_sparse_returns = int(config.adaptive_max_sparse_returns);
  try {
    solver_.prepare(params);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("range pipeline: method ") +
                                std::string(core::to_string(config.method)) +
                                ", m = " + std::to_string(m) + ": " + e.what());
  }
  config_.solver = solver_.params();

  width_ = width;
  height_ = height;
  m_ = m;
  base_frequency_hz_ = base_frequency_hz;
  unambiguous_range_m_ = float(core::kSpeedOfLight / (2.0 * base_frequency_hz));
  meters_per_radian_ = float(core::kSpeedOfLight / (4.0 * std::numbers::pi * base_frequency_hz));

  const std::size_t n = std::size_t(width) * height;
  ray_x_.assign(n, 0.0f);
  ray_y_.assign(n, 0.0f);
  ray_z_.assign(n, 0.0f);
  for (std::uint32_t v = 0; v < height; ++v)
    for (std::uint32_t u = 0; u < width; ++u) {
      const double x = (double(u) - k.cx) / k.fx, y = (double(v) - k.cy) / k.fy;
      const double norm = std::sqrt(x * x + y * y + 1.0);
      const std::size_t p = std::size_t(v) * width + u;
      ray_x_[p] = float(x / norm);
      ray_y_[p] = float(y / norm);
      ray_z_[p] = float(1.0 / norm);
    }
  tile_count_ = (n + kTilePixels - 1) / kTilePixels;
  tile_counts_.assign(tile_count_, {});

  thread_count_ =
      config.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : config.threads;
  thread_count_ = std::min<std::uint32_t>(thread_count_, std::uint32_t(tile_count_));
  thread_count_ = std::max<std::uint32_t>(thread_count_, 1);
  generation_ = 0;
  busy_ = 0;
  for (std::uint32_t t = 1; t < thread_count_; ++t)
    workers_.emplace_back([this, t] { worker_loop(t); });
  sequence_ = 0;
  prepared_ = true;
}

bool RangePipeline::matches(const msgs::MomentFrame& moments) const noexcept {
  return prepared_ && moments.width == width_ && moments.height == height_ && moments.m == m_ &&
         moments.base_frequency_hz == base_frequency_hz_;
}

void RangePipeline::worker_loop(std::uint32_t worker) noexcept {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    run_tiles(worker);
    {
      std::lock_guard lock(mutex_);
      --busy_;
    }
    done_.notify_one();
  }
}

void RangePipeline::run_tiles(std::uint32_t worker) noexcept {
  const std::size_t n = std::size_t(width_) * height_;
  for (;;) {
    const std::size_t tile = next_tile_.fetch_add(1, std::memory_order_relaxed);
    if (tile >= tile_count_) return;
    const std::size_t begin = tile * kTilePixels;
    process_tile(begin, std::min(n, begin + kTilePixels), worker);
  }
}

bool RangePipeline::process(const msgs::MomentFrame& moments, msgs::RangeFrame& out,
                            msgs::PointCloud* cloud) noexcept {
  if (!matches(moments)) return false;

  out.header = moments.header;
  out.header.sequence = sequence_;
  out.header.stamp_publish_ns = 0;
  out.width = width_;
  out.height = height_;
  out.max_returns = config_.max_returns;
  out.method = method_constant(config_.method);
  out.base_frequency_hz = base_frequency_hz_;
  out.unambiguous_range_m = unambiguous_range_m_;
  if (cloud != nullptr) {
    cloud->header = moments.header;
    cloud->header.sequence = sequence_;
    cloud->header.stamp_publish_ns = 0;
    cloud->width = width_;
    cloud->height = height_;
    cloud->fx = float(config_.intrinsics.fx);
    cloud->fy = float(config_.intrinsics.fy);
    cloud->cx = float(config_.intrinsics.cx);
    cloud->cy = float(config_.intrinsics.cy);
  }
  in_ = &moments;
  out_ = &out;
  cloud_ = cloud;
  next_tile_.store(0, std::memory_order_relaxed);
  {
    std::lock_guard lock(mutex_);
    ++generation_;
    busy_ = thread_count_ - 1;
  }
  wake_.notify_all();
  run_tiles(0);
  {
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0; });
  }

  statistics_ = {};
  for (const auto& counts : tile_counts_) {
    for (std::size_t s = 0; s < statistics_.status_counts.size(); ++s)
      statistics_.status_counts[s] += counts[s];
    statistics_.valid_points += counts[11];
  }
  ++sequence_;
  in_ = nullptr;
  out_ = nullptr;
  cloud_ = nullptr;
  return true;
}

void RangePipeline::process_tile(std::size_t begin, std::size_t end,
                                 std::uint32_t /*worker*/) noexcept {
  const std::size_t n = std::size_t(width_) * height_;
  const std::size_t count = end - begin;
  const msgs::MomentFrame& in = *in_;
  msgs::RangeFrame& out = *out_;

  core::MomentSpans spans;
  for (std::uint32_t j = 0; j <= m_; ++j) {
    spans.re[j] = std::span<const float>(in.moments_re.data() + j * n + begin, count);
    spans.im[j] = std::span<const float>(in.moments_im.data() + j * n + begin, count);
  }
  float* range = out.range_m.data() + begin;
  float* direct = out.direct.data() + begin;
  std::uint8_t* status = out.status.data() + begin;
  core::BatchOutputs outputs{
      .range = {range, count},
      .amplitude = {out.amplitude.data() + begin, count},
      .direct = {direct, count},
      .indirect = {out.indirect.data() + begin, count},
      .returns = {out.return_count.data() + begin, count},
      .confidence = {out.confidence.data() + begin, count},
      .status = {status, count},
  };
  // returns_* planes 0..max_returns − 1 straight from the solver; the planes beyond are not in
  // use (RangeFrame.max_returns) and stay unwritten.
  const std::uint32_t planes = config_.max_returns;
  for (std::uint32_t k = 0; k < planes; ++k) {
    outputs.returns_range[k] = {out.returns_range_m.data() + k * n + begin, count};
    outputs.returns_weight[k] = {out.returns_weight.data() + k * n + begin, count};
  }
  if (!solver_.run(spans, outputs)) {
    // Cannot happen for a prepared pipeline (spans are consistent); stay bounded anyway.
    std::fill_n(range, count, 0.0f);
    std::fill_n(out.amplitude.data() + begin, count, 0.0f);
    std::fill_n(direct, count, 0.0f);
    std::fill_n(out.indirect.data() + begin, count, 0.0f);
    std::fill_n(out.return_count.data() + begin, count, std::uint8_t(0));
    std::fill_n(out.confidence.data() + begin, count, 0.0f);
    std::fill_n(status, count, std::uint8_t(PixelStatus::numerical_failure));
    for (std::uint32_t k = 0; k < planes; ++k) {
      std::fill_n(out.returns_range_m.data() + k * n + begin, count, 0.0f);
      std::fill_n(out.returns_weight.data() + k * n + begin, count, 0.0f);
    }
  }

  std::array<std::uint32_t, 12> counts{};
  const float unambiguous = unambiguous_range_m_;
  // Range into [0, c/2f): the core reports a phase in [0, 2π) already; this guards rounding at
  // 2π and two_frequency's extended range.
  const auto wrap = [unambiguous](float v) noexcept {
    float r = finite_or_zero(v);
    if (r < 0.0f || r >= unambiguous) {
      r = std::fmod(r, unambiguous);
      if (r < 0.0f) r += unambiguous;
      if (!(r >= 0.0f && r < unambiguous)) r = 0.0f;
    }
    return r;
  };
  const core::BatchParams& params = solver_.params();
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t p = begin + i;
    const float r = wrap(range[i]);
    range[i] = r;

    const std::uint8_t upstream = in.status[p];
    std::uint8_t s = status[i];
    if (upstream_status_wins(upstream))
      s = upstream;
    else if (upstream == std::uint8_t(PixelStatus::biased) && s == std::uint8_t(PixelStatus::ok))
      s = std::uint8_t(PixelStatus::biased);
    status[i] = s;
    const std::uint8_t returns = out.return_count[begin + i];
    const bool valid = is_valid_point(s) && returns > 0;

    // Planes k < min(returns, max_returns) hold the returns (plane 0 = r, direct), the others 0
    // (the solver's rule); only the wrap is this layer's.
    for (std::uint32_t k = 0; k < planes; ++k) {
      float& plane_range = out.returns_range_m[k * n + p];
      plane_range = k == 0 ? (returns > 0 ? r : 0.0f) : wrap(plane_range);
    }

    // Range interval (docs/range.md): around the reported phase θ̂, the ranges where the sharp
    // upper bound of the Poisson-smoothed density still reaches its lower bound at θ̂. Searched
    // outward by doubling steps from 0.01 rad, then 6 bisections; capped at ±π.
    float lower_m = r, upper_m = r;
    if (config_.compute_range_interval && valid) {
      std::array<core::Complex<float>, core::kMaxSize> b{};
      for (std::uint32_t j = 0; j <= m_; ++j)
        b[j] = {in.moments_re[j * n + p], j == 0 ? 0.0f : in.moments_im[j * n + p]};
      const std::span<core::Complex<float>> work(b.data(), m_ + 1);
      if (b[0].real() > 0.0f) {
        // Biased already (calibration node) unless B − (1 − kBiasAcceptance)·ε·b₀·I fails.
        const float accept = params.relative_bias * float(1.0 - core::kBiasAcceptance);
        if (!core::levinson_shifted<float>(work, accept * b[0].real()).positive_definite)
          core::bias<float>(work, params.relative_bias, params.bias_mode);
        const auto model = core::smoothed_bounds_prepare<float>(
            std::span<const core::Complex<float>>(work), params.confidence_poisson_r);
        if (model.status == PixelStatus::ok) {
          const float theta = r / meters_per_radian_;
          const float floor = core::smoothed_bounds<float>(model, theta).lower;
          auto reaches = [&](float phase) {
            return core::smoothed_bounds<float>(model, phase).upper >= floor;
          };
          auto extent = [&](float sign) {
            float inside = 0.0f, step = 0.01f, outside = -1.0f;
            while (inside + step <= float(std::numbers::pi)) {
              if (!reaches(theta + sign * (inside + step))) {
                outside = inside + step;
                break;
              }
              inside += step;
              step *= 2.0f;
            }
            if (outside < 0.0f) return float(std::numbers::pi);
            for (int it = 0; it < 6; ++it) {
              const float mid = 0.5f * (inside + outside);
              (reaches(theta + sign * mid) ? inside : outside) = mid;
            }
            return inside;
          };
          lower_m = std::max(0.0f, r - extent(-1.0f) * meters_per_radian_);
          upper_m = r + extent(1.0f) * meters_per_radian_;
        }
      }
    }
    out.range_lower_m[p] = finite_or_zero(lower_m);
    out.range_upper_m[p] = finite_or_zero(upper_m);

    if (s < 11) ++counts[s];
    if (cloud_ != nullptr) {
      msgs::PointCloud& c = *cloud_;
      const float d = valid ? r : 0.0f;
      c.x[p] = d * ray_x_[p];
      c.y[p] = d * ray_y_[p];
      c.z[p] = d * ray_z_[p];
      c.intensity[p] = valid ? finite_or_zero(out.amplitude[p]) : 0.0f;
      c.confidence[p] = valid ? out.confidence[p] : 0.0f;
      c.valid[p] = valid ? 1 : 0;
    }
    if (valid) ++counts[11];
  }
  tile_counts_[begin / kTilePixels] = counts;
}

}  // namespace tofpipe::range
