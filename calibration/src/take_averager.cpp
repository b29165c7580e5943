#include "tofpipe/calibration/take_averager.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::calibration {
namespace {

constexpr std::size_t kChunk = 64;  // pixels per step of pass 1
using Chunk = std::array<std::array<float, kChunk>, kMaxTakes>;

// Sorts rows[0..count) per pixel column c < c_count: odd–even transposition (count rounds of
// compare–exchange of neighbouring rows; min/max per column, which vectorises over c).
void sort_network(Chunk& rows, std::uint32_t count, std::size_t c_count) noexcept {
  for (std::uint32_t round = 0; round < count; ++round)
    for (std::uint32_t i = round & 1u; i + 1 < count; i += 2) {
      float* a = rows[i].data();
      float* b = rows[i + 1].data();
      for (std::size_t c = 0; c < c_count; ++c) {
        const float lo = std::min(a[c], b[c]), hi = std::max(a[c], b[c]);
        a[c] = lo;
        b[c] = hi;
      }
    }
}

// Median of sorted rows per column; even count: mean of the two middle values.
void median_sorted(const Chunk& rows, std::uint32_t count, std::size_t c_count,
                   std::array<float, kChunk>& out) noexcept {
  const std::uint32_t half = count / 2;
  for (std::size_t c = 0; c < c_count; ++c)
    out[c] = count % 2 == 1 ? rows[half][c] : 0.5f * (rows[half - 1][c] + rows[half][c]);
}

// Per-pixel median over the takes of one component plane (re or im) at offset `at`.
void median_of(std::span<const DemodulatedFrame> takes, std::uint32_t count, std::size_t c_count,
               std::size_t at, std::vector<float> DemodulatedFrame::*plane, Chunk& scratch,
               std::array<float, kChunk>& out) noexcept {
  for (std::uint32_t t = 0; t < count; ++t) {
    const float* v = (takes[t].*plane).data() + at;
    std::copy(v, v + c_count, scratch[t].data());
  }
  sort_network(scratch, count, c_count);
  median_sorted(scratch, count, c_count, out);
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
  Votes votes;
  vote(takes, 0, n, votes);
  decide(count, votes, rejection);
  this->mean(takes, rejection, mean, 0, n);
  return true;
}

void TakeAverager::vote(std::span<const DemodulatedFrame> takes, std::size_t begin, std::size_t end,
                        Votes& votes) const noexcept {
  const std::uint32_t count = std::uint32_t(takes.size());
  // Only with ≥ 3 takes can the median tell them apart.
  if (count < 3) return;
  const std::size_t n = std::size_t(width_) * height_;
  const std::uint32_t moments = m_ + 1;
  // Chunks of kChunk pixels, each step a loop over the chunk's pixels (vectorises): medians by an
  // odd–even transposition sorting network over the takes (exact order statistics, so the same
  // medians as nth_element), distances accumulated component by component in the same order.
  // Every pixel's column of a chunk is computed alone, so where the chunks start does not matter.
  const float kappa2 = params_.outlier_threshold * params_.outlier_threshold;
  const float min_signal2 = params_.min_signal * params_.min_signal;
  alignas(64) std::array<std::array<float, kChunk>, kMaxTakes> sorted;
  alignas(64) std::array<std::array<float, kChunk>, kMaxTakes> distance;
  alignas(64) std::array<float, kChunk> median_re, median_im, scale2, typical;
  alignas(64) std::array<std::uint8_t, kChunk> any_saturated;
  for (std::size_t first = begin; first < end; first += kChunk) {
    const std::size_t c_count = std::min<std::size_t>(kChunk, end - first);
    any_saturated.fill(0);
    scale2.fill(0.0f);
    for (std::uint32_t t = 0; t < count; ++t) {
      const std::uint8_t* sat = takes[t].saturated.data() + first;
      for (std::size_t c = 0; c < c_count; ++c) any_saturated[c] |= sat[c];
      distance[t].fill(0.0f);
    }
    for (std::uint32_t j = 0; j < moments; ++j) {
      const std::size_t at = j * n + first;
      median_of(takes, count, c_count, at, &DemodulatedFrame::re, sorted, median_re);
      median_of(takes, count, c_count, at, &DemodulatedFrame::im, sorted, median_im);
      for (std::size_t c = 0; c < c_count; ++c)
        scale2[c] = std::max(scale2[c], median_re[c] * median_re[c] + median_im[c] * median_im[c]);
      for (std::uint32_t t = 0; t < count; ++t) {
        const float* re = takes[t].re.data() + at;
        const float* im = takes[t].im.data() + at;
        float* d = distance[t].data();
        for (std::size_t c = 0; c < c_count; ++c) {
          const float dr = re[c] - median_re[c];
          const float di = im[c] - median_im[c];
          d[c] += dr * dr + di * di;
        }
      }
    }
    for (std::uint32_t t = 0; t < count; ++t) sorted[t] = distance[t];
    sort_network(sorted, count, c_count);
    median_sorted(sorted, count, c_count, typical);
    for (std::size_t c = 0; c < c_count; ++c) {
      typical[c] = std::max(typical[c], 1e-12f * scale2[c]);
      // Only pixels with signal vote (no saturated take there, max_j |med_j| ≥ min_signal).
      const bool votes_here = !any_saturated[c] && scale2[c] >= min_signal2 && scale2[c] > 0 &&
                              std::isfinite(typical[c]);
      any_saturated[c] = votes_here;  // reused: 1 = this pixel votes
    }
    for (std::size_t c = 0; c < c_count; ++c) votes.voting += any_saturated[c];
    for (std::uint32_t t = 0; t < count; ++t) {
      std::uint32_t v = 0;
      for (std::size_t c = 0; c < c_count; ++c)
        v += std::uint32_t(any_saturated[c] && !(distance[t][c] <= kappa2 * typical[c]));
      votes.outlier[t] += v;
    }
  }
}

void TakeAverager::decide(std::uint32_t count, const Votes& votes,
                          TakeRejection& rejection) const noexcept {
  rejection = TakeRejection{};
  rejection.takes = count;
  rejection.voting_pixels = votes.voting;
  for (std::uint32_t t = 0; t < count && votes.voting > 0; ++t) {
    rejection.outlier_vote_fraction[t] = float(votes.outlier[t]) / float(votes.voting);
    if (rejection.outlier_vote_fraction[t] > params_.outlier_pixel_fraction) {
      rejection.rejected[t] = true;
      ++rejection.rejected_count;
    }
  }
}

void TakeAverager::mean(std::span<const DemodulatedFrame> takes, const TakeRejection& rejection,
                        DemodulatedFrame& mean, std::size_t first,
                        std::size_t last) const noexcept {
  // Pass 2: component-wise mean of the kept takes.
  const std::size_t n = std::size_t(width_) * height_;
  const std::size_t count = last - first;
  for (std::uint32_t j = 0; j <= m_; ++j) {
    std::fill_n(mean.re.data() + j * n + first, count, 0.0f);
    std::fill_n(mean.im.data() + j * n + first, count, 0.0f);
  }
  std::fill_n(mean.ambient.data() + first, count, 0.0f);
  std::fill_n(mean.saturated.data() + first, count, std::uint8_t{0});
  const std::uint32_t kept = rejection.takes - rejection.rejected_count;
  if (kept == 0) return;
  const float weight = 1.0f / float(kept);
  for (std::uint32_t t = 0; t < rejection.takes; ++t) {
    if (rejection.rejected[t]) continue;
    const DemodulatedFrame& take = takes[t];
    for (std::uint32_t j = 0; j <= m_; ++j) {
      float* re = mean.re.data() + j * n + first;
      float* im = mean.im.data() + j * n + first;
      const float* tre = take.re.data() + j * n + first;
      const float* tim = take.im.data() + j * n + first;
      for (std::size_t i = 0; i < count; ++i) {
        re[i] += weight * tre[i];
        im[i] += weight * tim[i];
      }
    }
    const float* ambient = take.ambient.data() + first;
    const std::uint8_t* saturated = take.saturated.data() + first;
    float* mean_ambient = mean.ambient.data() + first;
    std::uint8_t* mean_saturated = mean.saturated.data() + first;
    for (std::size_t p = 0; p < count; ++p) {
      mean_ambient[p] += weight * ambient[p];
      mean_saturated[p] |= saturated[p];
    }
  }
}

}  // namespace tofpipe::calibration
