// Averaging of N takes with rejection of outlier takes (seed 000 Sec. 6: "5–10 % of all captured
// images differ significantly from other images captured with the same configuration ... we
// automatically discard such outliers before averaging"; the sim models them as a phase slip of
// all quads of one take).
//
// The rule (docs/calibration.md, "Outlier takes"). For each pixel p and take t of the N takes:
//   med_j(p)  = component-wise median over the takes of Re b_j and Im b_j, j = 0..m;
//   d_t(p)    = Σ_j |b_j,t(p) − med_j(p)|²               (squared distance to the median take);
//   s(p)      = max(median_t d_t(p), (1e-6·max_j |med_j(p)|)²)   (typical distance; the floor
//               keeps noise-free data from dividing by zero);
//   take t votes "outlier" at p if d_t(p) > κ²·s(p)       (κ = outlier_threshold, default 3).
// Only pixels with signal vote: not saturated in any take and max_j |med_j| ≥ min_signal. A take
// is rejected if it votes outlier at more than `outlier_pixel_fraction` (default ½: a majority)
// of the voting pixels — a synchronisation glitch shifts the whole image, noise does not: for
// Gaussian noise d_t / median d is a ratio of χ² variables with 2(m+1) ≥ 3 degrees of freedom and
// exceeds κ² = 9 at a single pixel with probability < 1e-3, never at a majority. With N ≤ 2 no
// take can be told apart, so none is rejected. The kept takes are averaged component-wise.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tofpipe/calibration/moment_demodulator.hpp"

namespace tofpipe::calibration {

/// Largest number of takes averaged into one frame.
inline constexpr std::uint32_t kMaxTakes = 64;

struct TakeAveragingParams {
  float outlier_threshold = 3.0f;       ///< κ: distance ratio to the typical take distance [1]
  float outlier_pixel_fraction = 0.5f;  ///< share of voting pixels that rejects a take [1]
  float min_signal = 0.0f;              ///< a pixel votes if max_j |med_j| ≥ this [DN]
};

/// What the rejection decided for one set of takes.
struct TakeRejection {
  std::uint32_t takes = 0;
  std::uint32_t rejected_count = 0;
  std::array<bool, kMaxTakes> rejected{};
  std::array<float, kMaxTakes> outlier_vote_fraction{};  ///< per take, of the voting pixels
  std::uint32_t voting_pixels = 0;
  bool all_rejected() const noexcept { return takes > 0 && rejected_count == takes; }
};

class TakeAverager {
 public:
  /// Validates the parameters (throws std::invalid_argument naming the field and value).
  void prepare(std::uint32_t width, std::uint32_t height, std::uint32_t m,
               const TakeAveragingParams& params);

  /// Averages `takes` (each allocated for the prepared size and m) into `mean`: re/im averaged
  /// over the kept takes, ambient averaged, saturated = any kept take saturated. If every take is
  /// rejected, mean holds zeros and rejection.all_rejected() is true. Returns false (nothing
  /// written) for a size mismatch or takes.size() outside 1..kMaxTakes. noexcept, allocation-free.
  bool average(std::span<const DemodulatedFrame> takes, DemodulatedFrame& mean,
               TakeRejection& rejection) const noexcept;

  // average() in parts, for row bands (the calibration node's BandPool), for a caller whose
  // takes and mean are allocated for the prepared size and m and takes.size() is in 1..kMaxTakes
  // (not checked). vote() and mean() of disjoint pixel ranges may run concurrently; every pixel's
  // votes and mean depend on that pixel's takes only and the votes are integer counts, so any
  // split gives the same rejection and the same bits as average().
  struct Votes {
    std::array<std::uint32_t, kMaxTakes> outlier{};  ///< per take: pixels voting it outlier
    std::uint32_t voting = 0;                        ///< pixels that vote
  };
  /// Pass 1 over pixels [first, last): adds their votes (nothing with fewer than 3 takes).
  void vote(std::span<const DemodulatedFrame> takes, std::size_t first, std::size_t last,
            Votes& votes) const noexcept;
  /// The rejection of `count` takes from the votes summed over every pixel.
  void decide(std::uint32_t count, const Votes& votes, TakeRejection& rejection) const noexcept;
  /// Pass 2 over pixels [first, last): mean of the takes that `rejection` kept (zeros if none).
  void mean(std::span<const DemodulatedFrame> takes, const TakeRejection& rejection,
            DemodulatedFrame& mean, std::size_t first, std::size_t last) const noexcept;

  const TakeAveragingParams& params() const noexcept { return params_; }

 private:
  TakeAveragingParams params_;
  std::uint32_t width_ = 0, height_ = 0, m_ = 0;
};

}  // namespace tofpipe::calibration
