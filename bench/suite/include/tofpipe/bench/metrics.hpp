// The accuracy metrics of `tofpipe bench` (issue 6 §1; definitions in docs/bench.md):
//   * error statistics of |range − truth| over the valid pixels of a set (MAE, median, RMSE,
//     shares within 1/2/5 cm, outliers > 10 cm) and its quantiles 0, 0.01, …, 1;
//   * the Cramér–Rao lower bound on single-return range under the sim's moment noise;
//   * the Kolmogorov distance of two normalised cumulative densities on [0, 2π) (seed 000
//     Figs. 9 and 11 compare cumulative densities), for the transient methods' cdf_error.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace tofpipe::bench {

/// cdf_error's smoothing window: 2π/128 rad (≈ 5.1 cm of range at 23 MHz, c/(2f)/128).
inline constexpr double kCdfWindowRad = 2.0 * 3.14159265358979323846 / 128.0;

struct ErrorStats {
  std::uint64_t pixels = 0;  ///< valid pixels the statistics are over
  double mae_m = 0, median_m = 0, rmse_m = 0;
  double within_1cm = 0, within_2cm = 0, within_5cm = 0;  ///< shares of `pixels` [0, 1]
  double outlier_10cm = 0;                                ///< share with error > 10 cm
};

/// Statistics of absolute errors [m]; the median is the mean of the two middle order statistics
/// for even n. Empty input: all zero.
ErrorStats error_stats(std::span<const float> errors);

/// Quantiles q = 0, 1/steps, …, 1 of the errors (linear interpolation between order statistics,
/// "type 7"); steps + 1 values, empty for empty input.
std::vector<double> error_quantiles(std::span<const float> errors, int steps = 100);

/// CRLB on the standard deviation of single-return range [m] from the calibrated moments
/// b_j = a·e^{ijφ} + n_j, j = 1..m, n_j independent circular complex Gaussian with E|n_j|² = σ_j²,
/// a and φ unknown (b₀ carries no phase information):
///   I(φ) = Σ_j 2 j² a² / σ_j²,   std(d) ≥ c/(4πf) / sqrt(2 · snr₁² · Σ_j j² ρ_j²),
/// snr₁ = a/σ₁, ρ_j = σ₁/σ_j (all 1 for equal noise: Σ j² = m(m+1)(2m+1)/6). docs/bench.md
/// derives it. noise_ratio[j − 1] = ρ_j, size m.
double crlb_range_m(double snr1, double base_frequency_hz, std::span<const double> noise_ratio);
/// Equal noise on every harmonic.
double crlb_range_m(double snr1, double base_frequency_hz, std::uint32_t m);

/// A cumulative distribution of mass over phase [0, 2π): atoms (Diracs), a uniform part and
/// continuous pieces evaluated by callback. Built per pixel (not a hot path: allocates).
class PhaseDistribution {
 public:
  struct Atom {
    double phase = 0;  ///< [rad] in [0, 2π)
    double weight = 0;
  };
  void add_atom(double phase_rad, double weight);  ///< phase reduced modulo 2π
  void add_uniform(double mass);                   ///< spread evenly over [0, 2π)
  /// Mass uniformly over the unwrapped phase interval [begin, begin + width) (≥ 0, any length:
  /// wraps around 2π as often as it covers it).
  void add_box(double begin_rad, double width_rad, double weight);
  /// Exponentially modified Gaussian over unwrapped phase: N(μ, σ²) ∗ Exp(mean τ) (τ = 0:
  /// Gaussian, σ = 0: exponential), wrapped onto [0, 2π).
  void add_emg(double mu_rad, double sigma_rad, double tau_rad, double weight);
  /// A continuous cumulative H(φ) on [0, 2π] with H(0) = 0 (e.g. the MESE's, core/mese.hpp).
  void set_continuous(std::vector<double> phases, std::vector<double> cumulative);

  double total() const noexcept;
  /// Mass on [0, φ] (right-continuous; `left`: on [0, φ) instead), φ ∈ [0, 2π].
  double cumulative(double phase_rad, bool left = false) const noexcept;
  const std::vector<Atom>& atoms() const noexcept { return atoms_; }

 private:
  struct Piece {
    int kind;  // 0 box, 1 emg
    double a, b, c, weight;
  };
  double piece_cumulative(const Piece& p, double phase) const noexcept;
  std::vector<Atom> atoms_;
  std::vector<Piece> pieces_;
  double uniform_ = 0;
  std::vector<double> grid_, grid_cumulative_;  // tabulated continuous part (linear between)
};

/// Kolmogorov distance of the normalised cumulative densities (seed 000 Figs. 9/11 compare
/// cumulative densities): max_n |H̃_a(φ_n) − H̃_b(φ_n)| over φ_n = 2πn/grid, n = 0..grid, where
/// H̃ = H / H(2π) box-averaged over a window of `window_rad` around φ. Why the window: between a
/// Dirac and any continuous estimate (MESE) the plain sup is at least half the Dirac's share
/// however close the estimate's peak, and between two Diracs it jumps to their weight for any
/// shift; with the window a shift s < window costs (weight share)·s/window, so the number measures
/// where the mass is at that resolution. window 0: plain sampled H. −1 if a total is ≤ 0.
double kolmogorov_distance(const PhaseDistribution& a, const PhaseDistribution& b, int grid = 256,
                           double window_rad = kCdfWindowRad);

}  // namespace tofpipe::bench
