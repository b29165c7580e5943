#include "tofpipe/calibration/take_averager.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::calibration {
namespace {

// Median of values[0..n) (reorders them); even n: mean of the two middle values.
float median(float* values, std::uint32_t n) noexcept {
  const std::uint32_t half = n / 2;
  std::nth_element(values, values + half, values + n);
  const float upper = values[half];
  if (n % 2 == 1) return upper;
  const float lower = *std::max_element(values, values + half);
  return 0.5f * (lower + upper);
}

bool sized_for(const DemodulatedFrame& f, std::uint32_t w, std::uint32_t h,
               std::uint32_t m) noexcept {
  const std::size_t n = std::size_t(w) * h;
  return f.width == w && f.height == h && f.m == m && f.re.size() == (m + 1) * n &&
         f.im.size() == (m + 1) * n && f.ambient.size() == n && f.saturated.size() == n;
}

}  // namespace

void TakeAverager::prepare(std::uint32_t width, std::uint32_t height, std::uint32_t m,
                           const TakeAveragingParams& params) {
  if (!(params.outlier_threshold > 1.0f) || !std::isfinite(params.outlier_threshold))
    throw std::invalid_argument("take averaging: outlier_threshold " +
                                std::to_string(params.outlier_threshold) + " must be > 1");
  if (!(params.outlier_pixel_fraction > 0.0f && params.outlier_pixel_fraction < 1.0f))
    throw std::invalid_argument("take averaging: outlier_pixel_fraction " +
                                std::to_string(params.outlier_pixel_fraction) +
                                " must be in (0, 1)");
  if (!(params.min_signal >= 0.0f) || !std::isfinite(params.min_signal))
    throw std::invalid_argument("take averaging: min_signal " + std::to_string(params.min_signal) +
                                " must be finite and >= 0");
  if (m < 1 || m > msgs::Limits::MAX_ORDER)
    throw std::invalid_argument("take averaging: m " + std::to_string(m) + " outside 1.." +
                                std::to_string(msgs::Limits::MAX_ORDER));
  width_ = width;
  height_ = height;
  m_ = m;
  params_ = params;
}

bool TakeAverager::average(std::span<const DemodulatedFrame> takes, DemodulatedFrame& mean,
                           TakeRejection& rejection) const noexcept {
  const std::uint32_t count = std::uint32_t(takes.size());
  if (count < 1 || count > kMaxTakes || !sized_for(mean, width_, height_, m_)) return false;
  for (const auto& t : takes)
    if (!sized_for(t, width_, height_, m_)) return false;

  const std::size_t n = std::size_t(width_) * height_;
  const std::uint32_t moments = m_ + 1;
  rejection = TakeRejection{};
  rejection.takes = count;

  // Pass 1: votes of every signal pixel (only with ≥ 3 takes can the median tell them apart).
  if (count >= 3) {
    std::array<std::uint32_t, kMaxTakes> votes{};
    std::uint32_t voting = 0;
    const float kappa2 = params_.outlier_threshold * params_.outlier_threshold;
    std::array<float, kMaxTakes> scratch{};
    std::array<float, kMaxTakes> distance{};
    std::array<float, 2 * (msgs::Limits::MAX_ORDER + 1)> med{};
    for (std::size_t p = 0; p < n; ++p) {
      bool any_saturated = false;
      for (const auto& t : takes) any_saturated |= t.saturated[p] != 0;
      if (any_saturated) continue;
      float scale2 = 0;
      for (std::uint32_t j = 0; j < moments; ++j) {
        const std::size_t at = j * n + p;
        for (std::uint32_t t = 0; t < count; ++t) scratch[t] = takes[t].re[at];
        med[2 * j] = median(scratch.data(), count);
        for (std::uint32_t t = 0; t < count; ++t) scratch[t] = takes[t].im[at];
        med[2 * j + 1] = median(scratch.data(), count);
        scale2 = std::max(scale2, med[2 * j] * med[2 * j] + med[2 * j + 1] * med[2 * j + 1]);
      }
      if (!(scale2 >= params_.min_signal * params_.min_signal) || !(scale2 > 0)) continue;
      for (std::uint32_t t = 0; t < count; ++t) {
        float d = 0;
        for (std::uint32_t j = 0; j < moments; ++j) {
          const std::size_t at = j * n + p;
          const float dr = takes[t].re[at] - med[2 * j];
          const float di = takes[t].im[at] - med[2 * j + 1];
          d += dr * dr + di * di;
        }
        distance[t] = d;
        scratch[t] = d;
      }
      const float typical = std::max(median(scratch.data(), count), 1e-12f * scale2);
      if (!std::isfinite(typical)) continue;
      ++voting;
      for (std::uint32_t t = 0; t < count; ++t)
        votes[t] += std::uint32_t(!(distance[t] <= kappa2 * typical));
    }
    rejection.voting_pixels = voting;
    for (std::uint32_t t = 0; t < count && voting > 0; ++t) {
      rejection.outlier_vote_fraction[t] = float(votes[t]) / float(voting);
      if (rejection.outlier_vote_fraction[t] > params_.outlier_pixel_fraction) {
        rejection.rejected[t] = true;
        ++rejection.rejected_count;
      }
    }
  }

  // Pass 2: component-wise mean of the kept takes.
  std::fill(mean.re.begin(), mean.re.end(), 0.0f);
  std::fill(mean.im.begin(), mean.im.end(), 0.0f);
  std::fill(mean.ambient.begin(), mean.ambient.end(), 0.0f);
  std::fill(mean.saturated.begin(), mean.saturated.end(), std::uint8_t{0});
  const std::uint32_t kept = count - rejection.rejected_count;
  if (kept == 0) return true;
  const float weight = 1.0f / float(kept);
  for (std::uint32_t t = 0; t < count; ++t) {
    if (rejection.rejected[t]) continue;
    const DemodulatedFrame& take = takes[t];
    for (std::size_t i = 0; i < mean.re.size(); ++i) {
      mean.re[i] += weight * take.re[i];
      mean.im[i] += weight * take.im[i];
    }
    for (std::size_t p = 0; p < n; ++p) {
      mean.ambient[p] += weight * take.ambient[p];
      mean.saturated[p] |= take.saturated[p];
    }
  }
  return true;
}

}  // namespace tofpipe::calibration
