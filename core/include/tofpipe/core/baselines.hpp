// Baseline range estimators — the peers the paper compares against (seed 000 Sec. 6.1–6.2,
// Fig. 11–12), behind the same result shape as every other range method of the core.
//
//  * naive single-frequency four-bucket phase and amplitude (seed 002 Eqs. 3–5);
//  * two-frequency phase unwrapping (wrap counts chosen so both frequencies agree within the
//    extended unambiguous range c / (2·gcd(f1, f2)));
//  * a closed-form two-Dirac fit from b_1..b_4 (four frequencies f, 2f, 3f, 4f, Godbaz et al.
//    2012 style; seed 000 Fig. 11 uses 11, 22, 33, 44 MHz) by Prony / linear prediction.
//
// Four buckets → moment (our convention b_j = ∫h e^{+ijφ}dφ, conventions.hpp). Seed 002 Eq. 3
// models bucket ψ as i_ψ = (α/2)·cos(ψ − φ₀₀₂) + ambient with φ₀₀₂ = −2dω/c = −φ (its phase has
// the opposite sign of ours). For one return of weight w at our phase φ (α = w):
//    i_0 − i_180   = w cos φ            i_270 − i_90 = w sin φ
// so the moment at the bucket frequency is
//    b = (i_0 − i_180) + i·(i_270 − i_90) = w·e^{+iφ}     (ambient cancels in both differences)
// Eq. 4 is then φ = arg b (we use atan2 and wrap to [0, 2π)), Eq. 5 is α_est = |b| / 2 (the
// paper's α_est is half the return weight, because i_ψ carries the factor 1/2). For an
// arbitrary h the same linear map gives b = ∫h(φ) e^{+iφ} dφ (each bucket is ½∫h·cos(φ + ψ)).
// A sensor whose phase steps run the other way (ψ → −ψ) swaps i_90 and i_270.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::core {

/// One range estimate — the common result shape of the core's range methods.
template <class T>
struct RangeEstimate {
  T phase = 0;      ///< [rad] at the method's reference frequency (naive: in [0, 2π))
  T range = 0;      ///< [m]
  T amplitude = 0;  ///< weight of the return in moment units (b = amplitude·e^{+iφ})
  PixelStatus status = PixelStatus::no_signal;
};

// ---- four buckets ---------------------------------------------------------------------------

/// Four phase-stepped buckets at one frequency (seed 002 Eq. 3): ψ = 0, 90°, 180°, 270°.
template <class T>
struct FourBuckets {
  T i0 = 0;
  T i90 = 0;
  T i180 = 0;
  T i270 = 0;
};

/// Demodulation of a quad into the complex moment b = (i0 − i180) + i(i270 − i90) = w e^{+iφ}
/// (see the file comment for the derivation). The calibration node uses this.
template <class T>
constexpr Complex<T> four_bucket_to_moment(const FourBuckets<T>& q) noexcept {
  return {q.i0 - q.i180, q.i270 - q.i90};
}

/// The same demodulation over a row of pixels (structure of arrays): re = i0 − i180,
/// im = i270 − i90. All spans must have one length; returns false (writing nothing) otherwise.
bool four_bucket_to_moment_batch(std::span<const float> i0, std::span<const float> i90,
                                 std::span<const float> i180, std::span<const float> i270,
                                 std::span<float> re, std::span<float> im) noexcept;

/// Wraps a phase [rad] into [0, 2π); non-finite input gives 0. (Float rounding of −tiny + 2π
/// would give exactly 2π; that is mapped to 0 so ranges never equal the unambiguous range.)
template <class T>
T wrap_phase(T phase_rad) noexcept;

/// Seed 002 Eq. 4 as written: φ_est = atan((i_270 − i_90)/(i_0 − i_180)), evaluated with atan2
/// and wrapped to [0, 2π). Equals arg(four_bucket_to_moment(q)).
template <class T>
T four_bucket_phase(const FourBuckets<T>& q) noexcept;

/// Seed 002 Eq. 5 as written: α_est = ½·sqrt((i_0 − i_180)² + (i_270 − i_90)²) = |b| / 2.
template <class T>
T four_bucket_amplitude(const FourBuckets<T>& q) noexcept;

// ---- naive single frequency -----------------------------------------------------------------

/// Naive range from one moment b measured at frequency_hz: φ = arg b ∈ [0, 2π),
/// d = c φ / (4π f), amplitude = |b|. Status: no_signal if |b| ≤ min_amplitude (or b = 0),
/// invalid_measurement if b is not finite (outputs then 0).
template <class T>
RangeEstimate<T> naive_range(Complex<T> b, double frequency_hz, T min_amplitude = T(0)) noexcept;

/// Naive range straight from a quad (seed 002 Eqs. 4–5): naive_range(four_bucket_to_moment(q)).
template <class T>
RangeEstimate<T> naive_range(const FourBuckets<T>& q, double frequency_hz,
                             T min_amplitude = T(0)) noexcept;

// ---- two-frequency unwrapping ---------------------------------------------------------------

/// Greatest common divisor [Hz] of two frequencies, each rounded to a multiple of
/// resolution_hz first (16 MHz, 23 MHz → 1 MHz; 11 MHz, 22 MHz → 11 MHz). 0 if either is ≤ 0.
double frequency_gcd(double f1_hz, double f2_hz, double resolution_hz = 1.0) noexcept;

struct TwoFrequencyConfig {
  double low_frequency_hz = 0;   ///< f1 [Hz]
  double high_frequency_hz = 0;  ///< f2 > f1 [Hz]
  /// Largest range of interest [m]; 0 → the extended unambiguous range c / (2·gcd(f1, f2)).
  double max_range_m = 0;
  /// σ of the noise on each real component of both moments (moment units, > 0). It weights the
  /// two ranges (σ_φ = σ/|b|, σ_d = σ_φ·c/(4πf)) and scales the χ² test below.
  double noise_sigma = 1e-2;
  /// The best wrap pair must beat the runner-up by this much χ² (else: ambiguous).
  double ambiguity_margin_chi2 = 9.0;
  /// The best pair's χ² above this means no wrap pair makes the two agree (ambiguous).
  double max_consistency_chi2 = 36.0;
  /// |b| ≤ this at either frequency → no_signal.
  double min_amplitude = 0;
  /// Resolution [Hz] for the gcd (frequencies are rounded to it).
  double gcd_resolution_hz = 1.0;
};

/// Result: the common shape plus the evidence. phase is the unwrapped phase at f1 (it can
/// exceed 2π when the extended range does), range is the noise-weighted fusion of both.
template <class T>
struct TwoFrequencyEstimate {
  T phase = 0;      ///< [rad] unwrapped, at f1
  T range = 0;      ///< [m] in [0, extended range)
  T amplitude = 0;  ///< |b(f1)| (moment units)
  PixelStatus status = PixelStatus::no_signal;
  std::int32_t low_wraps = 0;   ///< n1: 2π wraps added at f1
  std::int32_t high_wraps = 0;  ///< n2: 2π wraps added at f2
  T chi2_best = 0;              ///< (d1 − d2)² / (σ_d1² + σ_d2²) of the chosen pair
  T chi2_runner_up = 0;         ///< same for the second-best pair (large if there is none)
  T sigma_range = 0;            ///< [m] 1-σ of the fused range
};

/// Prepared two-frequency unwrapper. The constructor validates and throws
/// std::invalid_argument (setup only); solve() is noexcept and allocation-free.
class TwoFrequencyUnwrapper {
 public:
  /// Largest number of low-frequency wrap candidates searched per pixel.
  static constexpr int kMaxCandidates = 4096;

  explicit TwoFrequencyUnwrapper(const TwoFrequencyConfig& config);

  template <class T>
  TwoFrequencyEstimate<T> solve(Complex<T> b_low, Complex<T> b_high) const noexcept;

  double gcd_hz() const noexcept { return gcd_hz_; }
  /// c / (2·gcd) [m]: the range after which both phases repeat together.
  double extended_range_m() const noexcept { return extended_range_m_; }
  /// Range actually searched [m] (≤ extended_range_m()).
  double search_range_m() const noexcept { return search_range_m_; }
  const TwoFrequencyConfig& config() const noexcept { return config_; }

 private:
  TwoFrequencyConfig config_;
  double gcd_hz_ = 0;
  double extended_range_m_ = 0;
  double search_range_m_ = 0;
  double meters_per_rad_low_ = 0;   // c / (4π f1)
  double meters_per_rad_high_ = 0;  // c / (4π f2)
  int low_candidates_ = 1;          // wraps n1 = 0 .. low_candidates_ − 1
};

// ---- two-Dirac closed form (Godbaz et al. 2012 style) ---------------------------------------

template <class T>
struct TwoDiracParams {
  /// A return is kept if its weight ≥ this × the larger weight; the first kept return is the
  /// range.
  T relative_weight_threshold = T(0.05);
  /// |det [b2 b1; b3 b2]| ≤ this × (|b2|² + |b1||b3|) → the data is (numerically) one return.
  T singular_tolerance = T(1e-4);
  /// Two returns closer than this [rad] (or a near-singular weight fit) → merged_returns.
  T min_separation_rad = T(0.05);
  /// max |b_j| ≤ this → no_signal.
  T min_amplitude = T(0);
};

template <class T>
struct TwoDiracFit {
  int returns = 0;            ///< 0, 1 or 2 returns found
  std::array<T, 2> phase{};   ///< [rad] in [0, 2π) at the base frequency, ascending
  std::array<T, 2> weight{};  ///< ≥ 0, moment units
  RangeEstimate<T> first;     ///< first return above the threshold: phase, range, amplitude
  PixelStatus status = PixelStatus::no_signal;
};

/// Closed-form two-Dirac fit from b[1..4] (b.size() ≥ 5; b[0] is not used — Godbaz et al. measure
/// only zero-mean modulations). Model b_j = w1 z1^j + w2 z2^j, z = e^{iφ}. Linear prediction
///    b_{j+2} + p1 b_{j+1} + p0 b_j = 0,  j = 1, 2   (2×2 complex solve)
/// then z1, z2 = roots of z² + p1 z + p0 (projected on the unit circle), and real weights by least
/// squares on b_1..b_4. Degenerate cases: a singular 2×2 (exactly one return) → one return at
/// arg b_1; merged or non-positive weights → one return; all small → no_signal; non-finite or
/// b.size() < 5 → invalid_measurement / bad_parameter. Never NaN.
template <class T>
TwoDiracFit<T> two_dirac_fit(std::span<const Complex<T>> b, double base_frequency_hz,
                             const TwoDiracParams<T>& params = {}) noexcept;

}  // namespace tofpipe::core
