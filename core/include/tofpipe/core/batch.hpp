// Batch (structure-of-arrays) range API: what the range node calls per row or tile.
//
//   BatchParams params{.method = Method::mese, .m = 4, .base_frequency_hz = 23e6};
//   BatchSolver solver(params);           // prepare(): validates, throws std::invalid_argument
//   solver.run(moments, outputs);         // noexcept, allocation-free, never NaN
//
// Inputs: for each harmonic j = 0..m a span of re and a span of im over the pixels (b_j of our
// convention, conventions.hpp; b_0 is real, im[0] may be empty). Outputs: spans over the same
// pixels; an empty output span is simply not written. Per pixel:
//   range        [m]  first return / first MESE peak above the relative threshold (0 if none)
//   amplitude         weight of that return in moment units (MESE: b₀ after biasing)
//   direct            weight of the direct (first) return (Sec. 5.1); naive/two_frequency:
//                     = amplitude; MESE (a density): the Christoffel mass at the first peak, the
//                     largest mass a return there can carry (christoffel.hpp)
//   indirect          sum of the other returns' weights (naive/two_frequency: 0, not separable;
//                     MESE: b₀ − direct)
//   returns           number of returns found (MESE: number of peaks above the threshold)
//   returns_range[k]  [m] the k-th return above the threshold in ascending range, k <
//   returns_weight[k] kMaxReturns (k = 0: range / direct); 0 for k ≥ returns (MESE: the
//                     Christoffel mass at each peak)
//   confidence        ∈ [0, 1] from the Sec. 5.2 bounds when compute_confidence, else 0
//   status            PixelStatus as uint8
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "tofpipe/core/baselines.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/mese_range.hpp"
#include "tofpipe/core/model_selection.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/pisarenko_range.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

enum class Method : std::uint8_t {
  naive,          ///< arg b_1 at the base frequency (seed 002 Eq. 4)
  two_frequency,  ///< unwrapping of two harmonics (or two configured frequencies)
  two_dirac,      ///< closed-form two-Dirac fit from b_1..b_4 (needs m ≥ 4)
  mese,           ///< first local maximum of the MESE above the threshold (Sec. 5.3)
  pisarenko,      ///< first Pisarenko return above the threshold (Sec. 5.1)
  adaptive,       ///< per pixel: single / sparse (Pisarenko) / diffuse (MESE) by model selection
                  ///< (sparse with > adaptive_max_sparse_returns returns → MESE; pixels the
                  ///< screen of adaptive_screen.hpp proves diffuse skip select_model)
};

std::string_view to_string(Method method) noexcept;
/// "naive", "two_frequency", "two_dirac", "mese", "pisarenko", "adaptive".
std::optional<Method> method_from_string(std::string_view name) noexcept;

/// Structure-of-arrays moments of a run of pixels.
struct MomentSpans {
  std::array<std::span<const float>, kMaxSize> re{};  ///< re[j][pixel], j = 0..m
  std::array<std::span<const float>, kMaxSize> im{};  ///< im[j][pixel]; im[0] may be empty
};

/// Returns per pixel that BatchOutputs / PixelResult can carry (= RangeFrame's
/// Limits.MAX_RETURNS; range/ asserts they agree). Methods that find more keep the first ones.
inline constexpr int kMaxReturns = 4;

/// Structure-of-arrays outputs; every non-empty span must have the pixel count.
struct BatchOutputs {
  std::span<float> range{};
  std::span<float> amplitude{};
  std::span<float> direct{};
  std::span<float> indirect{};
  std::span<std::uint8_t> returns{};
  std::span<float> confidence{};
  std::span<std::uint8_t> status{};
  /// All returns above the relative threshold, ascending in range: plane k holds the k-th
  /// (k = 0: = range, direct), 0 where k ≥ returns. Pisarenko / adaptive sparse: the K-Dirac fit's
  /// returns (weights Eq. 4, moment units); two_dirac: both returns; MESE (and adaptive's diffuse
  /// pixels): the further peaks, each weighted by the Christoffel mass there (as direct); naive /
  /// two_frequency / single return: plane 0 only. Empty planes are not written (no cost).
  std::array<std::span<float>, kMaxReturns> returns_range{};
  std::array<std::span<float>, kMaxReturns> returns_weight{};
};

struct BatchParams {
  Method method = Method::mese;
  int m = 0;                     ///< number of harmonics 1..kMaxOrder
  double base_frequency_hz = 0;  ///< f [Hz] of harmonic 1
  /// |b_1| (naive), or b₀ (MESE/Pisarenko) at or below this → no_signal [moment units].
  float min_amplitude = 0;
  /// A return / peak counts if its weight (density) ≥ this × the strongest (Sec. 5.1, 5.3).
  float relative_threshold = 0.1f;

  // MESE / Pisarenko / adaptive: biasing (Sec. 4.3).
  bool apply_bias = true;  ///< bias b before MESE so that λ_min ≥ ε (Sec. 6 does)
  float relative_bias = float(kDefaultRelativeBias);
  BiasMode bias_mode = BiasMode::raise_b0;
  bool estimate_b0 = false;  ///< b₀ was not measured: estimate it (Sec. 4.3) before anything

  // two_frequency: which two harmonics (j_low < j_high ≤ m) carry the two frequencies, and
  // optionally their true frequencies when they are not j·f (e.g. 16 and 23 MHz in slots 1, 2).
  int harmonic_low = 1;
  int harmonic_high = 2;
  double low_frequency_hz = 0;   ///< 0 → harmonic_low · base_frequency_hz
  double high_frequency_hz = 0;  ///< 0 → harmonic_high · base_frequency_hz
  double max_range_m = 0;        ///< 0 → extended unambiguous range c/(2 gcd)
  /// σ of the noise per real component of each b_j [moment units]: two_frequency weights and
  /// χ² test; adaptive model selection (as σ·√2 per complex moment).
  double noise_sigma = 1e-2;
  double ambiguity_margin_chi2 = 9.0;
  /// adaptive: a pixel that model selection calls sparse with more than this many returns is
  /// solved as diffuse (MESE) instead; 0 = max(1, m − 2), i.e. a sparse decision needs at least
  /// 4 real degrees of freedom in its χ² test (ν = 2(m − K)). On the noisy, biased moments of the
  /// reference scenes "sparse with K ≥ m − 1" is mostly the PSD boundary the calibration's biasing
  /// creates, not a sparse scene, and its first return is ≈ 2× worse than MESE's (docs/range.md
  /// "Acceptance status and findings"). m keeps every sparse decision (select_model's own policy).
  int adaptive_max_sparse_returns = 0;

  /// Confidence (Sec. 5.2, B's Karlsson–Georgiou bounds; every method): lower/upper of the sharp
  /// bounds on the Poisson-smoothed density (kernel P_r) at the reported range, on the biased
  /// moments. 1: the moments pin the density there down; (1−r)²/(1+r)²: anything goes. Off by
  /// default (O(m³) per pixel); when off, or for pixels without a return, confidence is 0.
  bool compute_confidence = false;
  float confidence_poisson_r = 0.9f;

  // two_dirac
  float singular_tolerance = 1e-4f;
  float min_separation_rad = 0.05f;
};

/// Result of one pixel (what run() writes into the spans).
struct PixelResult {
  float range = 0;
  float amplitude = 0;
  float direct = 0;
  float indirect = 0;
  std::uint8_t returns = 0;
  float confidence = 0;
  PixelStatus status = PixelStatus::no_signal;
  /// Returns 2..kMaxReturns above the threshold, ascending in range [m] / weight [moment units]:
  /// further_*[k − 1] is BatchOutputs plane k (plane 0 is range / direct); 0 beyond `returns`.
  std::array<float, kMaxReturns - 1> further_range{};
  std::array<float, kMaxReturns - 1> further_weight{};
};

class BatchSolver {
 public:
  /// Pixels per tile of the MESE batch path (stack scratch of run(), gcc -fstack-usage of the call
  /// chain: MESE ≈ 58 KiB, adaptive ≈ 105 KiB with the confidence pass).
  static constexpr std::size_t kMeseTilePixels = 128;

  BatchSolver() = default;
  /// = prepare(params).
  explicit BatchSolver(const BatchParams& params);

  /// Validates params and precomputes; throws std::invalid_argument naming the field and value.
  void prepare(const BatchParams& params);

  /// Solves every pixel. Returns false (and writes nothing) if the solver is not prepared, a
  /// needed input span is missing or the spans differ in length. noexcept, allocation-free.
  bool run(const MomentSpans& moments, const BatchOutputs& outputs) const noexcept;

  /// One pixel, b[0..m] (b.size() must be m + 1; else bad_parameter). run() is exactly this
  /// per pixel, except for the MESE of Method::mese and of adaptive's diffuse pixels: run() takes
  /// those in tiles of kMeseTilePixels through the SIMD batch pair mese_prepare_batch +
  /// mese_range_fast_batch, whose Newton refinement of the peaks may round differently from the
  /// per-pixel mese_range_fast (peak phase within ~1e-5 rad; batch_test states the tolerance);
  /// statuses, returns and amplitudes are the same.
  /// Method::pisarenko runs in tiles of kMeseTilePixels through pisarenko_fast_batch (16 pixels
  /// per SIMD pass, FMA contraction rounds differently from pisarenko_fast on ill-conditioned
  /// pixels: range within 2e-3 rad × c/(4πf), amplitudes within 5e-3 b₀; batch_test states it).
  PixelResult solve_pixel(std::span<const Complex<float>> b) const noexcept;

  /// Number of pixels of a MomentSpans (0 when the shapes are inconsistent).
  std::size_t pixel_count(const MomentSpans& moments) const noexcept;

  const BatchParams& params() const noexcept { return params_; }
  /// adaptive: the K_max in use (params().adaptive_max_sparse_returns, 0 resolved to max(1, m −
  /// 2)).
  int max_sparse_returns() const noexcept { return max_sparse_returns_; }
  bool prepared() const noexcept { return prepared_; }

 private:
  PixelResult solve_naive(std::span<const Complex<float>> b) const noexcept;
  PixelResult solve_two_frequency(std::span<const Complex<float>> b) const noexcept;
  PixelResult solve_two_dirac(std::span<const Complex<float>> b) const noexcept;
  PixelResult solve_mese(std::span<const Complex<float>> b) const noexcept;
  PixelResult solve_pisarenko(std::span<const Complex<float>> b) const noexcept;
  PixelResult solve_adaptive(std::span<const Complex<float>> b) const noexcept;
  ModelDecision<float> decide_model(std::span<const Complex<float>> b) const noexcept;
  PixelResult adaptive_result(std::span<const Complex<float>> b,
                              const ModelDecision<float>& decision,
                              const PixelResult& diffuse_result) const noexcept;
  void mese_tile(const std::array<std::span<const float>, kMaxSize>& re,
                 const std::array<std::span<const float>, kMaxSize>& im,
                 std::span<PixelResult> results) const noexcept;
  void mese_tile_solve(const std::array<std::span<const float>, kMaxSize>& input_re,
                       const std::array<std::span<const float>, kMaxSize>& input_im,
                       const std::array<std::span<const float>, kMaxSize>& re,
                       const std::array<std::span<const float>, kMaxSize>& im,
                       std::span<MeseModel<float>> models,
                       std::span<const std::uint8_t> shifted_positive,
                       std::span<PixelResult> results) const noexcept;
  float bias_acceptance_shift() const noexcept;
  void run_mese(const MomentSpans& moments, std::size_t n, const BatchOutputs& out) const noexcept;
  void run_adaptive(const MomentSpans& moments, std::size_t n,
                    const BatchOutputs& out) const noexcept;
  void run_pisarenko(const MomentSpans& moments, std::size_t n,
                     const BatchOutputs& out) const noexcept;
  void run_per_pixel(const MomentSpans& moments, std::size_t n,
                     const BatchOutputs& out) const noexcept;
  bool wants_confidence(const PixelResult& result) const noexcept;
  void finish(std::span<const Complex<float>> b, PixelResult& result,
              bool with_confidence = true) const noexcept;
  PixelResult solve_unfinished(std::span<const Complex<float>> b) const noexcept;
  void mese_returns(const MeseRange<float>& peak, PixelResult& result,
                    std::array<float, kMaxReturns>& phase) const noexcept;
  void mese_weights(const std::array<float, kMaxReturns>& mass, PixelResult& result) const noexcept;
  PixelResult solve_method(std::span<const Complex<float>> b) const noexcept;
  void confidence_tile(const std::array<std::span<const float>, kMaxSize>& re,
                       const std::array<std::span<const float>, kMaxSize>& im,
                       std::span<PixelResult> results) const noexcept;
  PixelResult first_return_of(const PisarenkoResult<float>& fit) const noexcept;
  float confidence_at(std::span<const Complex<float>> b, float phase_rad) const noexcept;

  BatchParams params_;
  bool prepared_ = false;
  std::optional<TwoFrequencyUnwrapper> unwrapper_;
  TwoDiracParams<float> two_dirac_params_;
  PisarenkoOptions<float> pisarenko_options_;  // pisarenko_fast (Method::pisarenko)
  // Adaptive's K-return pisarenko_fit (no fast variant): the reference options.
  PisarenkoOptions<float> pisarenko_fit_options_;
  float meters_per_radian_ = 0;  // c / (4π f) [m/rad]
  int max_sparse_returns_ = 1;   // adaptive: resolved adaptive_max_sparse_returns
  MeseRangeOptions mese_range_options_;
  PisarenkoRangeOptions pisarenko_range_options_;
};

}  // namespace tofpipe::core
