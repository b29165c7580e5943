#include "tofpipe/bench/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/range/evaluation.hpp"

namespace tofpipe::bench {
namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

double wrap(double phase) {
  double r = std::fmod(phase, kTwoPi);
  if (r < 0) r += kTwoPi;
  return r;
}

double normal_cdf(double z) {
  return 0.5 * std::erfc(-z / std::numbers::sqrt2);
}

// Unwrapped CDF of N(μ, σ²) ∗ Exp(mean τ) at x.
double emg_cdf(double x, double mu, double sigma, double tau) {
  if (sigma <= 0 && tau <= 0) return x >= mu ? 1.0 : 0.0;
  if (tau <= 0) return normal_cdf((x - mu) / sigma);
  if (sigma <= 0) return x <= mu ? 0.0 : -std::expm1(-(x - mu) / tau);
  const double z = (x - mu) / sigma;
  const double r = sigma / tau;
  // exp(−(x−μ)/τ + σ²/2τ²)·Φ(z − r), in logs: the exponent alone can overflow where Φ vanishes.
  const double tail = normal_cdf(z - r);
  const double second = tail <= 0 ? 0.0 : std::exp(-z * r + 0.5 * r * r + std::log(tail));
  return std::clamp(normal_cdf(z) - second, 0.0, 1.0);
}
}  // namespace

ErrorStats error_stats(std::span<const float> errors) {
  const range::ErrorStatistics r = range::error_statistics(errors);
  return {.pixels = r.pixels,
          .mae_m = r.mae_m,
          .median_m = r.median_m,
          .rmse_m = r.rmse_m,
          .within_1cm = r.within_1cm,
          .within_2cm = r.within_2cm,
          .within_5cm = r.within_5cm,
          .outlier_10cm = r.outlier_rate};
}

std::vector<double> error_quantiles(std::span<const float> errors, int steps) {
  std::vector<double> q;
  if (errors.empty() || steps < 1) return q;
  std::vector<float> sorted(errors.begin(), errors.end());
  std::sort(sorted.begin(), sorted.end());
  const double last = double(sorted.size() - 1);
  for (int i = 0; i <= steps; ++i) {
    const double h = last * double(i) / steps;
    const auto lo = std::size_t(std::floor(h));
    const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
    q.push_back(sorted[lo] + (h - double(lo)) * (double(sorted[hi]) - sorted[lo]));
  }
  return q;
}

double crlb_range_m(double snr1, double base_frequency_hz, std::span<const double> noise_ratio) {
  double sum = 0;
  for (std::size_t j = 1; j <= noise_ratio.size(); ++j)
    sum += double(j * j) * noise_ratio[j - 1] * noise_ratio[j - 1];
  if (!(snr1 > 0) || !(sum > 0) || !(base_frequency_hz > 0)) return 0;
  const double meters_per_radian =
      core::kSpeedOfLight / (4.0 * std::numbers::pi * base_frequency_hz);
  return meters_per_radian / std::sqrt(2.0 * snr1 * snr1 * sum);
}

double crlb_range_m(double snr1, double base_frequency_hz, std::uint32_t m) {
  std::vector<double> ones(m, 1.0);
  return crlb_range_m(snr1, base_frequency_hz, ones);
}

void PhaseDistribution::add_atom(double phase_rad, double weight) {
  if (weight > 0) atoms_.push_back({wrap(phase_rad), weight});
}
void PhaseDistribution::add_uniform(double mass) {
  if (mass > 0) uniform_ += mass;
}
void PhaseDistribution::add_box(double begin_rad, double width_rad, double weight) {
  if (weight <= 0) return;
  if (width_rad <= 0) return add_atom(begin_rad, weight);
  pieces_.push_back({0, begin_rad, width_rad, 0, weight});
}
void PhaseDistribution::add_emg(double mu_rad, double sigma_rad, double tau_rad, double weight) {
  if (weight <= 0) return;
  if (sigma_rad <= 0 && tau_rad <= 0) return add_atom(mu_rad, weight);
  pieces_.push_back({1, mu_rad, sigma_rad, tau_rad, weight});
}
void PhaseDistribution::set_continuous(std::vector<double> phases, std::vector<double> cumulative) {
  grid_ = std::move(phases);
  grid_cumulative_ = std::move(cumulative);
}

double PhaseDistribution::total() const noexcept {
  return cumulative(kTwoPi);
}

double PhaseDistribution::piece_cumulative(const Piece& p, double phase) const noexcept {
  // Mass whose phase, reduced modulo 2π, lies in [0, phase]: Σ_k G(phase + 2πk) − G(2πk) over
  // the turns k the piece reaches (G: the unwrapped CDF).
  auto G = [&](double x) {
    if (p.kind == 0) return std::clamp((x - p.a) / p.b, 0.0, 1.0);
    return emg_cdf(x, p.a, p.b, p.c);
  };
  double low = p.a, high = p.a + p.b;
  if (p.kind == 1) {
    low = p.a - 10 * p.b;
    high = p.a + 10 * p.b + 40 * p.c;
  }
  const int k0 = int(std::floor(low / kTwoPi)) - 1, k1 = int(std::floor(high / kTwoPi)) + 1;
  double mass = 0;
  for (int k = k0; k <= k1; ++k) mass += G(phase + kTwoPi * k) - G(kTwoPi * k);
  return p.weight * mass;
}

double PhaseDistribution::cumulative(double phase_rad, bool left) const noexcept {
  const double phase = std::clamp(phase_rad, 0.0, kTwoPi);
  double h = uniform_ * phase / kTwoPi;
  for (const Atom& a : atoms_) h += (left ? a.phase < phase : a.phase <= phase) ? a.weight : 0.0;
  for (const Piece& p : pieces_) h += piece_cumulative(p, phase);
  if (grid_.size() >= 2) {
    const auto it = std::upper_bound(grid_.begin(), grid_.end(), phase);
    if (it == grid_.end()) {
      h += grid_cumulative_.back();
    } else if (it != grid_.begin()) {
      const std::size_t i = std::size_t(it - grid_.begin());
      const double t = (phase - grid_[i - 1]) / (grid_[i] - grid_[i - 1]);
      h += grid_cumulative_[i - 1] + t * (grid_cumulative_[i] - grid_cumulative_[i - 1]);
    }
  }
  return h;
}

double kolmogorov_distance(const PhaseDistribution& a, const PhaseDistribution& b, int grid,
                           double window_rad) {
  const double ta = a.total(), tb = b.total();
  if (!(ta > 0) || !(tb > 0)) return -1;
  // The box average of H over [φ − w/2, φ + w/2] by the midpoint rule (kSub points: a Dirac's
  // step becomes a ramp of kSub steps); H is 0 below 0 and the total above 2π.
  constexpr int kSub = 16;
  auto smoothed = [&](const PhaseDistribution& d, double total, double phase) {
    if (window_rad <= 0) return d.cumulative(phase) / total;
    double sum = 0;
    for (int k = 0; k < kSub; ++k) {
      const double x = phase + window_rad * ((k + 0.5) / kSub - 0.5);
      sum += x < 0 ? 0.0 : (x > kTwoPi ? total : d.cumulative(x));
    }
    return sum / (kSub * total);
  };
  double worst = 0;
  for (int i = 0; i <= grid; ++i) {
    const double phase = kTwoPi * i / grid;
    worst = std::max(worst, std::abs(smoothed(a, ta, phase) - smoothed(b, tb, phase)));
  }
  return worst;
}

}  // namespace tofpipe::bench
