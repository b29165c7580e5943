// Baseline range estimators (see baselines.hpp for the four-bucket ↔ moment derivation).
#include "tofpipe/core/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace tofpipe::core {

namespace {

template <class T>
bool finite(Complex<T> z) noexcept {
  return std::isfinite(z.real()) && std::isfinite(z.imag());
}

template <class T>
T meters_per_radian(double frequency_hz) noexcept {
  return T(kSpeedOfLight / (4.0 * std::numbers::pi * frequency_hz));
}

// Circular distance of two phases [rad] in [0, π].
template <class T>
T circular_distance(T a, T b) noexcept {
  T d = std::fabs(a - b);
  d = std::fmod(d, T(kTwoPi));
  return std::min(d, T(kTwoPi) - d);
}

}  // namespace

template <class T>
T wrap_phase(T phase_rad) noexcept {
  if (!std::isfinite(phase_rad)) return T(0);
  constexpr T two_pi = T(kTwoPi);
  T wrapped = std::fmod(phase_rad, two_pi);
  if (wrapped < T(0)) wrapped += two_pi;
  // −tiny + 2π rounds to 2π in float; the range must stay below the unambiguous range.
  if (wrapped >= two_pi) wrapped = T(0);
  return wrapped;
}

bool four_bucket_to_moment_batch(std::span<const float> i0, std::span<const float> i90,
                                 std::span<const float> i180, std::span<const float> i270,
                                 std::span<float> re, std::span<float> im) noexcept {
  const std::size_t n = i0.size();
  if (i90.size() != n || i180.size() != n || i270.size() != n || re.size() != n || im.size() != n)
    return false;
  for (std::size_t p = 0; p < n; ++p) {  // vectorises: two subtractions per pixel
    re[p] = i0[p] - i180[p];
    im[p] = i270[p] - i90[p];
  }
  return true;
}

template <class T>
T four_bucket_phase(const FourBuckets<T>& q) noexcept {
  return wrap_phase(std::atan2(q.i270 - q.i90, q.i0 - q.i180));
}

template <class T>
T four_bucket_amplitude(const FourBuckets<T>& q) noexcept {
  return T(0.5) * std::hypot(q.i0 - q.i180, q.i270 - q.i90);
}

template <class T>
RangeEstimate<T> naive_range(Complex<T> b, double frequency_hz, T min_amplitude) noexcept {
  RangeEstimate<T> out;
  if (!finite(b) || !(frequency_hz > 0.0)) {
    out.status = finite(b) ? PixelStatus::bad_parameter : PixelStatus::invalid_measurement;
    return out;
  }
  // |b| by sqrt of the norm (cheap); hypot only when the norm overflows (huge finite input).
  const T norm = b.real() * b.real() + b.imag() * b.imag();
  const T amplitude = std::isfinite(norm) ? std::sqrt(norm) : std::hypot(b.real(), b.imag());
  if (!std::isfinite(amplitude)) {  // |b| itself overflows
    out.status = PixelStatus::invalid_measurement;
    return out;
  }
  out.amplitude = amplitude;
  if (!(amplitude > min_amplitude) || amplitude == T(0)) {
    out.status = PixelStatus::no_signal;
    return out;
  }
  // atan2 ∈ [−π, π]: one conditional turn instead of fmod; 2π after rounding maps to 0.
  T phase = std::atan2(b.imag(), b.real());
  if (phase < T(0)) phase += T(kTwoPi);
  if (phase >= T(kTwoPi)) phase = T(0);
  out.phase = phase;
  out.range = phase * meters_per_radian<T>(frequency_hz);
  out.status = PixelStatus::ok;
  return out;
}

template <class T>
RangeEstimate<T> naive_range(const FourBuckets<T>& q, double frequency_hz,
                             T min_amplitude) noexcept {
  return naive_range(four_bucket_to_moment(q), frequency_hz, min_amplitude);
}

// ---- two-frequency unwrapping ---------------------------------------------------------------

double frequency_gcd(double f1_hz, double f2_hz, double resolution_hz) noexcept {
  if (!(f1_hz > 0.0) || !(f2_hz > 0.0) || !(resolution_hz > 0.0)) return 0.0;
  const double a_units = std::round(f1_hz / resolution_hz);
  const double b_units = std::round(f2_hz / resolution_hz);
  if (a_units < 1.0 || b_units < 1.0 || a_units > 9e18 || b_units > 9e18) return 0.0;
  auto a = static_cast<std::uint64_t>(a_units);
  auto b = static_cast<std::uint64_t>(b_units);
  while (b != 0) {
    const std::uint64_t r = a % b;
    a = b;
    b = r;
  }
  return static_cast<double>(a) * resolution_hz;
}

TwoFrequencyUnwrapper::TwoFrequencyUnwrapper(const TwoFrequencyConfig& config) : config_(config) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("TwoFrequencyUnwrapper: " + what);
  };
  if (!(config.low_frequency_hz > 0.0) || !std::isfinite(config.low_frequency_hz))
    fail("low_frequency_hz must be > 0, got " + std::to_string(config.low_frequency_hz));
  if (!(config.high_frequency_hz > config.low_frequency_hz) ||
      !std::isfinite(config.high_frequency_hz))
    fail("high_frequency_hz must be > low_frequency_hz = " +
         std::to_string(config.low_frequency_hz) + ", got " +
         std::to_string(config.high_frequency_hz));
  if (!(config.noise_sigma > 0.0) || !std::isfinite(config.noise_sigma))
    fail("noise_sigma must be > 0, got " + std::to_string(config.noise_sigma));
  if (!(config.ambiguity_margin_chi2 >= 0.0))
    fail("ambiguity_margin_chi2 must be >= 0, got " + std::to_string(config.ambiguity_margin_chi2));
  if (!(config.max_consistency_chi2 > 0.0))
    fail("max_consistency_chi2 must be > 0, got " + std::to_string(config.max_consistency_chi2));
  if (!(config.max_range_m >= 0.0) || !std::isfinite(config.max_range_m))
    fail("max_range_m must be >= 0 (0 = extended unambiguous range), got " +
         std::to_string(config.max_range_m));
  if (!(config.min_amplitude >= 0.0))
    fail("min_amplitude must be >= 0, got " + std::to_string(config.min_amplitude));
  if (!(config.gcd_resolution_hz > 0.0))
    fail("gcd_resolution_hz must be > 0, got " + std::to_string(config.gcd_resolution_hz));

  gcd_hz_ =
      frequency_gcd(config.low_frequency_hz, config.high_frequency_hz, config.gcd_resolution_hz);
  if (!(gcd_hz_ > 0.0)) fail("frequencies are below gcd_resolution_hz");
  extended_range_m_ = unambiguous_range(gcd_hz_);
  search_range_m_ = config.max_range_m > 0.0 ? std::min(config.max_range_m, extended_range_m_)
                                             : extended_range_m_;
  meters_per_rad_low_ = kSpeedOfLight / (4.0 * std::numbers::pi * config.low_frequency_hz);
  meters_per_rad_high_ = kSpeedOfLight / (4.0 * std::numbers::pi * config.high_frequency_hz);
  const double low_period_m = unambiguous_range(config.low_frequency_hz);
  const double candidates = std::ceil(search_range_m_ / low_period_m - 1e-9);
  if (candidates > kMaxCandidates)
    fail("search range " + std::to_string(search_range_m_) + " m needs " +
         std::to_string(candidates) + " wrap candidates at f1 (max " +
         std::to_string(kMaxCandidates) + "); set max_range_m");
  low_candidates_ = std::max(1, static_cast<int>(candidates));
}

template <class T>
TwoFrequencyEstimate<T> TwoFrequencyUnwrapper::solve(Complex<T> b_low,
                                                     Complex<T> b_high) const noexcept {
  TwoFrequencyEstimate<T> out;
  if (!finite(b_low) || !finite(b_high)) {
    out.status = PixelStatus::invalid_measurement;
    return out;
  }
  // Work in double: ranges up to the extended range need more than float's 24 bits of
  // wrap arithmetic, and it is a handful of operations per candidate.
  const double a_low = std::abs(Complex<double>(b_low));
  const double a_high = std::abs(Complex<double>(b_high));
  if (!std::isfinite(a_low) || !std::isfinite(a_high)) {
    out.status = PixelStatus::invalid_measurement;
    return out;
  }
  out.amplitude = T(a_low);
  if (!(a_low > config_.min_amplitude) || !(a_high > config_.min_amplitude) || a_low == 0.0 ||
      a_high == 0.0) {
    out.status = PixelStatus::no_signal;
    return out;
  }
  const double phi_low = wrap_phase(std::arg(Complex<double>(b_low)));
  const double phi_high = wrap_phase(std::arg(Complex<double>(b_high)));
  // σ_d = σ_φ · c/(4πf), σ_φ = σ/|b| (first order, per real component σ).
  const double sigma_low = config_.noise_sigma / a_low * meters_per_rad_low_;
  const double sigma_high = config_.noise_sigma / a_high * meters_per_rad_high_;
  const double variance_sum = sigma_low * sigma_low + sigma_high * sigma_high;
  const double high_period_rad = kTwoPi;
  // Candidates beyond the search range (plus 3σ, so noise at the edge does not drop the truth).
  const double range_limit = search_range_m_ + 3.0 * std::sqrt(variance_sum);

  double best_chi2 = std::numeric_limits<double>::infinity();
  double runner_up_chi2 = std::numeric_limits<double>::infinity();
  int best_n1 = 0;
  double best_n2 = 0;
  double best_d1 = 0;
  double best_d2 = 0;
  for (int n1 = 0; n1 < low_candidates_; ++n1) {
    const double d1 = (phi_low + kTwoPi * n1) * meters_per_rad_low_;
    if (d1 > range_limit) break;
    const double n2 = std::round((d1 / meters_per_rad_high_ - phi_high) / high_period_rad);
    const double d2 = (phi_high + kTwoPi * n2) * meters_per_rad_high_;
    const double diff = d1 - d2;
    const double chi2 = diff * diff / variance_sum;
    if (chi2 < best_chi2) {
      runner_up_chi2 = best_chi2;
      best_chi2 = chi2;
      best_n1 = n1;
      best_n2 = n2;
      best_d1 = d1;
      best_d2 = d2;
    } else if (chi2 < runner_up_chi2) {
      runner_up_chi2 = chi2;
    }
  }
  const double w_low = 1.0 / (sigma_low * sigma_low);
  const double w_high = 1.0 / (sigma_high * sigma_high);
  double fused = (w_low * best_d1 + w_high * best_d2) / (w_low + w_high);
  // The pattern of both phases repeats every extended range; d ≈ D_ext is d ≈ 0.
  fused = std::fmod(fused, extended_range_m_);
  if (fused < 0.0) fused += extended_range_m_;
  if (fused >= extended_range_m_) fused = 0.0;

  constexpr double kNoRunnerUp = 1e30;  // finite stand-in: outputs never carry inf
  out.range = T(fused);
  out.phase = T(fused / meters_per_rad_low_);
  out.low_wraps = best_n1;
  out.high_wraps = static_cast<std::int32_t>(best_n2);
  out.chi2_best = T(std::min(best_chi2, kNoRunnerUp));
  out.chi2_runner_up = T(std::min(runner_up_chi2, kNoRunnerUp));
  out.sigma_range = T(std::sqrt(1.0 / (w_low + w_high)));
  const bool inconsistent = !(best_chi2 <= config_.max_consistency_chi2);
  const bool close_call = runner_up_chi2 - best_chi2 < config_.ambiguity_margin_chi2;
  out.status = (inconsistent || close_call) ? PixelStatus::ambiguous : PixelStatus::ok;
  return out;
}

// ---- two-Dirac closed form ------------------------------------------------------------------

template <class T>
TwoDiracFit<T> two_dirac_fit(std::span<const Complex<T>> b, double base_frequency_hz,
                             const TwoDiracParams<T>& params) noexcept {
  using C = Complex<T>;
  TwoDiracFit<T> out;
  if (b.size() < 5 || !(base_frequency_hz > 0.0)) {
    out.status = PixelStatus::bad_parameter;
    out.first.status = out.status;
    return out;
  }
  const C b1 = b[1], b2 = b[2], b3 = b[3], b4 = b[4];
  T largest = 0;
  for (int j = 1; j <= 4; ++j) {
    if (!finite(b[j])) {
      out.status = PixelStatus::invalid_measurement;
      out.first.status = out.status;
      return out;
    }
    largest = std::max(largest, std::max(std::fabs(b[j].real()), std::fabs(b[j].imag())));
  }
  if (!(largest > params.min_amplitude) || largest == T(0)) {
    out.status = PixelStatus::no_signal;
    out.first.status = out.status;
    return out;
  }
  // Normalise so products of four moments cannot overflow (huge but finite input).
  const T inv_scale = T(1) / largest;
  const std::array<C, 5> nb = {C(0), b1 * inv_scale, b2 * inv_scale, b3 * inv_scale,
                               b4 * inv_scale};
  const C n1 = nb[1], n2 = nb[2], n3 = nb[3], n4 = nb[4];
  // Weights are fitted on the normalised moments and scaled back, clamped to stay finite.
  const auto unscale = [&](T w) { return std::min(w * largest, std::numeric_limits<T>::max()); };
  const T mpr = meters_per_radian<T>(base_frequency_hz);

  // Least-squares real weight of one return at phase φ: w = Re Σ_j e^{−ijφ} b_j / 4.
  const auto single_weight = [&](T phase) {
    const C u = std::polar(T(1), -phase);
    C uj = u;
    T acc = 0;
    for (int j = 1; j <= 4; ++j) {
      acc += (uj * nb[j]).real();
      uj *= u;
    }
    return unscale(std::max(T(0), acc / T(4)));
  };
  const auto finish_single = [&](T phase, PixelStatus status) {
    out.returns = 1;
    out.phase = {wrap_phase(phase), T(0)};
    out.weight = {single_weight(out.phase[0]), T(0)};
    out.status = status;
    if (!(out.weight[0] > T(0))) {
      out.returns = 0;
      out.status = PixelStatus::no_return;
    }
  };

  const C det = n2 * n2 - n1 * n3;
  const T det_scale = std::norm(n2) + std::abs(n1) * std::abs(n3);
  bool two_found = false;
  if (std::abs(det) > params.singular_tolerance * det_scale && det_scale > T(0)) {
    // Multiply by 1/det (one real division) instead of two complex divisions (__divsc3).
    const C inv_det = std::conj(det) * (T(1) / std::norm(det));
    const C p1 = (n1 * n4 - n2 * n3) * inv_det;
    const C p0 = (n3 * n3 - n2 * n4) * inv_det;
    // Roots of z² + p1 z + p0 without cancellation: q = −(p1 ± √disc)/2 with the larger |·|.
    const C root_disc = std::sqrt(p1 * p1 - T(4) * p0);
    const C plus = p1 + root_disc, minus = p1 - root_disc;
    const C q = T(-0.5) * (std::norm(plus) >= std::norm(minus) ? plus : minus);
    if (std::norm(q) > T(0) && finite(q) && finite(p0)) {
      const C z1 = q, z2 = p0 * std::conj(q) * (T(1) / std::norm(q));
      if (finite(z2) && std::norm(z2) > T(0)) {
        T phi1 = wrap_phase(std::arg(z1)), phi2 = wrap_phase(std::arg(z2));
        // Unit phasors by normalising the roots (no sin/cos), in the order of their phases.
        C unit1 = z1 * (T(1) / std::abs(z1)), unit2 = z2 * (T(1) / std::abs(z2));
        if (phi2 < phi1) {
          std::swap(phi1, phi2);
          std::swap(unit1, unit2);
        }
        if (circular_distance(phi1, phi2) < params.min_separation_rad) {
          // Closer than the fit can tell apart: one merged return at the weighted phase.
          finish_single(std::arg(unit1 + unit2), PixelStatus::merged_returns);
        } else {
          // Normal equations of min Σ_j |b_j − w1 u1^j − w2 u2^j|², real w: G w = r.
          const C u1 = unit1, u2 = unit2;
          const C rel = std::conj(u1) * u2;  // e^{i(φ2 − φ1)}
          C rel_j = rel, u1_conj_j = std::conj(u1), u2_conj_j = std::conj(u2);
          T g12 = 0, r1 = 0, r2 = 0;
          for (int j = 1; j <= 4; ++j) {
            g12 += rel_j.real();
            r1 += (u1_conj_j * nb[j]).real();
            r2 += (u2_conj_j * nb[j]).real();
            rel_j *= rel;
            u1_conj_j *= std::conj(u1);
            u2_conj_j *= std::conj(u2);
          }
          const T det_g = T(16) - g12 * g12;
          if (det_g <= T(16) * T(1e-4)) {
            finish_single(std::arg(u1 + u2), PixelStatus::merged_returns);
          } else {
            T w1 = (T(4) * r1 - g12 * r2) / det_g;
            T w2 = (T(4) * r2 - g12 * r1) / det_g;
            if (w1 > T(0) && w2 > T(0)) {
              two_found = true;
              out.returns = 2;
              out.phase = {phi1, phi2};
              out.weight = {unscale(w1), unscale(w2)};
              out.status = PixelStatus::ok;
            } else if (w1 > T(0) || w2 > T(0)) {
              // A negative weight is not a physical return: keep the positive one.
              finish_single(w1 > w2 ? phi1 : phi2, PixelStatus::ok);
            } else {
              finish_single(std::arg(b1), PixelStatus::no_return);
            }
          }
        }
      } else {
        finish_single(std::arg(b1), PixelStatus::ok);
      }
    } else {
      finish_single(std::arg(b1), PixelStatus::ok);
    }
  } else {
    // Hankel matrix singular: the data is one return, b_j = w z^j.
    finish_single(std::arg(b1), PixelStatus::ok);
  }

  // First return above the relative threshold → range.
  if (out.returns == 0) {
    out.first.status = out.status == PixelStatus::ok ? PixelStatus::no_return : out.status;
    return out;
  }
  int first = 0;
  if (two_found) {
    const T strongest = std::max(out.weight[0], out.weight[1]);
    if (out.weight[0] < params.relative_weight_threshold * strongest) {
      // The earlier return is below threshold: it is not reported.
      out.phase = {out.phase[1], T(0)};
      out.weight = {out.weight[1], T(0)};
      out.returns = 1;
    } else if (out.weight[1] < params.relative_weight_threshold * strongest) {
      out.phase[1] = T(0);
      out.weight[1] = T(0);
      out.returns = 1;
    }
  }
  out.first.phase = out.phase[first];
  out.first.range = out.phase[first] * mpr;
  out.first.amplitude = out.weight[first];
  out.first.status = out.status;
  return out;
}

// ---- instantiations -------------------------------------------------------------------------

#define TOFPIPE_BASELINES_INSTANTIATE(T)                                                   \
  template T wrap_phase<T>(T) noexcept;                                                    \
  template T four_bucket_phase<T>(const FourBuckets<T>&) noexcept;                         \
  template T four_bucket_amplitude<T>(const FourBuckets<T>&) noexcept;                     \
  template RangeEstimate<T> naive_range<T>(Complex<T>, double, T) noexcept;                \
  template RangeEstimate<T> naive_range<T>(const FourBuckets<T>&, double, T) noexcept;     \
  template TwoFrequencyEstimate<T> TwoFrequencyUnwrapper::solve<T>(Complex<T>, Complex<T>) \
      const noexcept;                                                                      \
  template TwoDiracFit<T> two_dirac_fit<T>(std::span<const Complex<T>>, double,            \
                                           const TwoDiracParams<T>&) noexcept;

TOFPIPE_BASELINES_INSTANTIATE(float)
TOFPIPE_BASELINES_INSTANTIATE(double)
#undef TOFPIPE_BASELINES_INSTANTIATE

}  // namespace tofpipe::core
