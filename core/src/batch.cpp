// Batch SoA range API: validation at prepare(), per-pixel dispatch in run().
#include "tofpipe/core/batch.hpp"

#include "tofpipe/core/adaptive_screen.hpp"
#include "tofpipe/core/christoffel.hpp"
#include "tofpipe/core/error_bounds.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/mese_range.hpp"
#include "tofpipe/core/model_selection.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/pisarenko_fast.hpp"
#include "tofpipe/core/pisarenko_range.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace tofpipe::core {

namespace {

constexpr std::array<std::string_view, 6> kMethodNames = {"naive", "two_frequency", "two_dirac",
                                                          "mese",  "pisarenko",     "adaptive"};

/// λ_min(B) ≥ ε·b₀ from the MESE model alone (O(m)): x*Bx = ∫h |Σ conj(x_j) e^{ijφ}|² ≥
/// 2π·min h·‖x‖² and min h ≥ (q₀/2π)/(Σ|q_k|)², so λ_min ≥ q₀/(Σ|q_k|)². Written with the
/// dimensionless p = b₀q (p₀ ≥ (ε_rel + 1e-4)(Σ|p_k|)²): (Σ|q_k|)² underflows in float for b₀
/// above ≈ 1e19 and would prove anything. 1e-4 covers the float rounding of the model (Theorem 1
/// holds to ~1e-6 relative).
bool mese_bound_proves_bias(const MeseModel<float>& model, float relative_bias) noexcept {
  float p_sum = 0;
  for (int k = 0; k <= model.m; ++k) p_sum += std::abs(model.p[k]);
  return model.p[0].real() >= (relative_bias + 1e-4f) * p_sum * p_sum;
}

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("BatchSolver::prepare: " + what);
}

std::string str(double v) {
  return std::to_string(v);
}

// Bounded copy of a float result (the methods already avoid NaN; this is the last guard).
float finite_or_zero(float v) noexcept {
  return std::isfinite(v) ? v : 0.0f;
}

/// The last guard of the house rule, nothing non-finite leaves the core: solve_pixel's (finish());
/// run()'s tile paths apply the same guard plane by plane in write_tile_output.
void guard_finite(PixelResult& result) noexcept {
  result.range = finite_or_zero(result.range);
  result.amplitude = finite_or_zero(result.amplitude);
  result.direct = finite_or_zero(result.direct);
  result.indirect = finite_or_zero(result.indirect);
  result.confidence = std::clamp(finite_or_zero(result.confidence), 0.0f, 1.0f);
  for (float& v : result.further_range) v = finite_or_zero(v);
  for (float& v : result.further_weight) v = finite_or_zero(v);
}

/// What adaptive adds to the decided model's result: the decision's status where the model's own
/// is ok (e.g. invalid_measurement beyond noise, not repaired), and no confidence yet (the
/// confidence pass runs after, see batch.hpp).
void hand_over_decision(PixelStatus decision_status, PixelResult& r) noexcept {
  if (r.status == PixelStatus::ok && decision_status != PixelStatus::ok) r.status = decision_status;
  r.confidence = 0;
}

bool all_finite(std::span<const Complex<float>> b) noexcept {
  bool finite = true;
  for (const auto& z : b) finite = finite && std::isfinite(z.real()) && std::isfinite(z.imag());
  return finite;
}

PixelResult from_estimate(const RangeEstimate<float>& e) noexcept {
  PixelResult r;
  r.status = e.status;
  if (e.status == PixelStatus::ok) {
    r.range = e.range;
    r.amplitude = e.amplitude;
    r.direct = e.amplitude;
    r.returns = 1;
  } else {
    r.amplitude = finite_or_zero(e.amplitude);
  }
  return r;
}

}  // namespace

std::string_view to_string(Method method) noexcept {
  const auto i = static_cast<std::size_t>(method);
  return i < kMethodNames.size() ? kMethodNames[i] : std::string_view("unknown");
}

std::optional<Method> method_from_string(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kMethodNames.size(); ++i)
    if (kMethodNames[i] == name) return static_cast<Method>(i);
  return std::nullopt;
}

BatchSolver::BatchSolver(const BatchParams& params) {
  prepare(params);
}

void BatchSolver::prepare(const BatchParams& params) {
  prepared_ = false;
  unwrapper_.reset();
  if (static_cast<std::size_t>(params.method) >= kMethodNames.size())
    fail("method " + std::to_string(static_cast<int>(params.method)) + " is not a Method");
  if (params.m < 1 || params.m > kMaxOrder)
    fail("m must be in 1.." + std::to_string(kMaxOrder) + ", got " + std::to_string(params.m));
  if (!(params.base_frequency_hz > 0.0) || !std::isfinite(params.base_frequency_hz))
    fail("base_frequency_hz must be > 0, got " + str(params.base_frequency_hz));
  if (!(params.min_amplitude >= 0.0f) || !std::isfinite(params.min_amplitude))
    fail("min_amplitude must be >= 0, got " + str(params.min_amplitude));
  if (!(params.relative_threshold >= 0.0f && params.relative_threshold < 1.0f))
    fail("relative_threshold must be in [0, 1), got " + str(params.relative_threshold));
  if (params.compute_confidence &&
      !(params.confidence_poisson_r > 0.0f && params.confidence_poisson_r < 1.0f))
    fail("confidence_poisson_r must be in (0, 1), got " + str(params.confidence_poisson_r));
  if (!(params.relative_bias > 0.0f && params.relative_bias < 1.0f))
    fail("relative_bias (ε / b0) must be in (0, 1), got " + str(params.relative_bias));

  switch (params.method) {
    case Method::naive:
      break;
    case Method::two_frequency: {
      if (params.harmonic_low < 1 || params.harmonic_high <= params.harmonic_low ||
          params.harmonic_high > params.m)
        fail("two_frequency needs 1 <= harmonic_low < harmonic_high <= m = " +
             std::to_string(params.m) + ", got " + std::to_string(params.harmonic_low) + ", " +
             std::to_string(params.harmonic_high));
      TwoFrequencyConfig config;
      config.low_frequency_hz = params.low_frequency_hz > 0.0
                                    ? params.low_frequency_hz
                                    : params.harmonic_low * params.base_frequency_hz;
      config.high_frequency_hz = params.high_frequency_hz > 0.0
                                     ? params.high_frequency_hz
                                     : params.harmonic_high * params.base_frequency_hz;
      config.max_range_m = params.max_range_m;
      config.noise_sigma = params.noise_sigma;
      config.ambiguity_margin_chi2 = params.ambiguity_margin_chi2;
      config.min_amplitude = params.min_amplitude;
      try {
        unwrapper_.emplace(config);
      } catch (const std::invalid_argument& e) {
        fail(std::string("two_frequency: ") + e.what());
      }
      break;
    }
    case Method::two_dirac:
      if (params.m < 4)
        fail("two_dirac needs b_1..b_4 (m >= 4), got m = " + std::to_string(params.m));
      if (!(params.singular_tolerance > 0.0f) || !(params.min_separation_rad >= 0.0f))
        fail("two_dirac: singular_tolerance must be > 0 and min_separation_rad >= 0, got " +
             str(params.singular_tolerance) + ", " + str(params.min_separation_rad));
      two_dirac_params_ = {.relative_weight_threshold = params.relative_threshold,
                           .singular_tolerance = params.singular_tolerance,
                           .min_separation_rad = params.min_separation_rad,
                           .min_amplitude = params.min_amplitude};
      break;
    case Method::pisarenko:
    case Method::mese:
    case Method::adaptive:
      if (!(params.relative_threshold > 0.0f))
        fail(std::string(to_string(params.method)) +
             ": relative_threshold must be in (0, 1) for the return / peak search, got " +
             str(params.relative_threshold));
      if (params.method == Method::adaptive &&
          (!(params.noise_sigma >= 0.0) || !std::isfinite(params.noise_sigma)))
        fail("adaptive: noise_sigma must be >= 0, got " + str(params.noise_sigma));
      if (params.method == Method::adaptive &&
          (params.adaptive_max_sparse_returns < 0 || params.adaptive_max_sparse_returns > params.m))
        fail(
            "adaptive: adaptive_max_sparse_returns must lie in 0..m = " + std::to_string(params.m) +
            ", got " + std::to_string(params.adaptive_max_sparse_returns));
      // The order-specialised fast path (docs/conventions.md Sec. 6a) with its own defaults.
      pisarenko_options_ = pisarenko_fast_default_options();
      pisarenko_options_.no_signal_level = params.min_amplitude;
      pisarenko_fit_options_ = PisarenkoOptions<float>{};
      pisarenko_fit_options_.no_signal_level = params.min_amplitude;
      break;
  }
  params_ = params;
  max_sparse_returns_ = params.adaptive_max_sparse_returns != 0 ? params.adaptive_max_sparse_returns
                                                                : std::max(1, params.m - 2);
  meters_per_radian_ = float(phase_to_range(1.0, params.base_frequency_hz));
  mese_range_options_ = {.relative_threshold = params.relative_threshold,
                         .base_frequency_hz = params.base_frequency_hz};
  pisarenko_range_options_ = {.relative_threshold = params.relative_threshold,
                              .base_frequency_hz = params.base_frequency_hz};
  prepared_ = true;
}

std::size_t BatchSolver::pixel_count(const MomentSpans& moments) const noexcept {
  const std::size_t n = moments.re[0].size();
  for (int j = 1; j <= params_.m; ++j)
    if (moments.re[j].size() != n || moments.im[j].size() != n) return 0;
  if (!moments.im[0].empty() && moments.im[0].size() != n) return 0;
  return n;
}

bool BatchSolver::run(const MomentSpans& moments, const BatchOutputs& out) const noexcept {
  if (!prepared_) return false;
  const std::size_t n = pixel_count(moments);
  if (n == 0) {
    // Either an empty run (nothing to do) or inconsistent input spans (refused).
    bool all_empty = moments.im[0].empty();
    for (int j = 0; j <= params_.m; ++j)
      all_empty = all_empty && moments.re[j].empty() && moments.im[j].empty();
    return all_empty;
  }
  const auto fits = [n](auto span) { return span.empty() || span.size() == n; };
  if (!fits(out.range) || !fits(out.amplitude) || !fits(out.direct) || !fits(out.indirect) ||
      !fits(out.returns) || !fits(out.confidence) || !fits(out.status))
    return false;
  for (int k = 0; k < kMaxReturns; ++k)
    if (!fits(out.returns_range[k]) || !fits(out.returns_weight[k])) return false;
  if (params_.method == Method::mese) {
    run_mese(moments, n, out);
    return true;
  }
  if (params_.method == Method::adaptive) {
    run_adaptive(moments, n, out);
    return true;
  }
  if (params_.method == Method::pisarenko) {
    run_pisarenko(moments, n, out);
    return true;
  }
  run_per_pixel(moments, n, out);
  return true;
}

PixelResult BatchSolver::solve_pixel(std::span<const Complex<float>> b) const noexcept {
  // finish() of a refused pixel (bad shape or non-finite b) is a no-op: it has no return, so no
  // confidence is taken from b, and its outputs are zeros already.
  PixelResult result = solve_unfinished(b);
  finish(b, result);
  return result;
}

PixelResult BatchSolver::solve_unfinished(std::span<const Complex<float>> b) const noexcept {
  // solve_pixel without finish() (confidence and the finite guard): the one input check of the
  // per-pixel paths (the tiled paths check finiteness per tile the same way, all_finite).
  PixelResult result;
  if (!prepared_ || b.size() != static_cast<std::size_t>(params_.m + 1))
    result.status = PixelStatus::bad_parameter;
  else if (!all_finite(b))
    result.status = PixelStatus::invalid_measurement;
  else
    result = solve_method(b);
  return result;
}

PixelResult BatchSolver::solve_method(std::span<const Complex<float>> b) const noexcept {
  PixelResult result;
  switch (params_.method) {
    case Method::naive:
      result = solve_naive(b);
      break;
    case Method::two_frequency:
      result = solve_two_frequency(b);
      break;
    case Method::two_dirac:
      result = solve_two_dirac(b);
      break;
    case Method::mese:
      result = solve_mese(b);
      break;
    case Method::pisarenko:
      result = solve_pisarenko(b);
      break;
    case Method::adaptive:
      result = solve_adaptive(b);
      break;
  }
  return result;
}

void BatchSolver::finish(std::span<const Complex<float>> b, PixelResult& result,
                         bool with_confidence) const noexcept {
  if (with_confidence && wants_confidence(result))
    result.confidence = confidence_at(b, result.range / meters_per_radian_);
  guard_finite(result);
}

PixelResult BatchSolver::solve_naive(std::span<const Complex<float>> b) const noexcept {
  return from_estimate(naive_range(b[1], params_.base_frequency_hz, params_.min_amplitude));
}

PixelResult BatchSolver::solve_two_frequency(std::span<const Complex<float>> b) const noexcept {
  const auto e = unwrapper_->solve(b[params_.harmonic_low], b[params_.harmonic_high]);
  PixelResult r;
  r.status = e.status;
  r.amplitude = e.amplitude;
  if (e.status == PixelStatus::ok || e.status == PixelStatus::ambiguous) {
    // An ambiguous pixel still carries the best candidate (bounded), flagged.
    r.range = e.range;
    r.direct = e.amplitude;
    r.returns = 1;
  }
  return r;
}

PixelResult BatchSolver::solve_two_dirac(std::span<const Complex<float>> b) const noexcept {
  const auto fit = two_dirac_fit<float>(b, params_.base_frequency_hz, two_dirac_params_);
  PixelResult r;
  r.status = fit.status;
  r.returns = static_cast<std::uint8_t>(fit.returns);
  if (fit.returns > 0) {
    r.range = fit.first.range;
    r.amplitude = fit.first.amplitude;
    r.direct = fit.first.amplitude;
    r.indirect = fit.weight[0] + fit.weight[1] - fit.first.amplitude;
    // two_dirac_fit drops a return below the threshold, so returns == 2 means both count; its
    // phases ascend, the first is plane 0.
    if (fit.returns > 1) {
      r.further_range[0] = fit.phase[1] * meters_per_radian_;
      r.further_weight[0] = fit.weight[1];
    }
  }
  return r;
}

PixelResult BatchSolver::solve_mese(std::span<const Complex<float>> b) const noexcept {
  PixelResult r;
  std::array<Complex<float>, kMaxSize> moments{};
  std::copy(b.begin(), b.end(), moments.begin());
  const std::span<Complex<float>> work(moments.data(), b.size());
  if (params_.estimate_b0) estimate_b0<float>(work, params_.relative_bias);
  if (!(work[0].real() > params_.min_amplitude) || !(work[0].real() > 0.0f)) {
    r.status = PixelStatus::no_signal;
    return r;
  }
  // Sec. 4.3 / 6: bias so that λ_min ≥ ε·b₀ (repairs indefinite B and makes Eq. 2 applicable).
  // bias() changes b only when λ_min(B) < ε, and finding λ_min costs an eigen solve, so first
  // try to prove λ_min ≥ ε cheaply:
  //  (1) from the MESE itself: B = (∫h e^{i(j−k)φ}) for the MESE density h (Theorem 1), so
  //      x*Bx = ∫h |Σ conj(x_j) e^{ijφ}|² ≥ 2π·min h·‖x‖², and min h = (q₀/2π)/max D ≥
  //      (q₀/2π)/(Σ|q_k|)²: λ_min ≥ q₀/(Σ|q_k|)² (O(m));
  //  (2) else B − (1 − kBiasAcceptance)·εI positive definite (one Levinson run, Prop. 1): the
  //      calibration node biased the pixel already (toeplitz.hpp kBiasAcceptance: single owner).
  bool biased = false;
  MeseModel<float> model = mese_prepare<float>(work);
  if (params_.apply_bias) {
    const float b0 = work[0].real();
    bool proven = false;
    if (model.status == PixelStatus::ok) {
      proven = mese_bound_proves_bias(model, params_.relative_bias);
      if (!proven)
        proven = levinson_shifted<float>(work, bias_acceptance_shift() * b0).positive_definite;
    }
    if (!proven) {
      biased = bias<float>(work, params_.relative_bias, params_.bias_mode).changed;
      if (biased) model = mese_prepare<float>(work);
    }
  }
  // MESE gives a density, not return weights: amplitude is the total light b₀ (after biasing);
  // direct and the further returns' weights are the Christoffel mass there (mese_weights).
  r.amplitude = work[0].real();
  if (model.status != PixelStatus::ok && model.status != PixelStatus::biased) {
    r.status = model.status;
    return r;
  }
  const MeseRange<float> peak = mese_range_fast<float>(model, mese_range_options_);
  r.status = peak.status;
  if (peak.status != PixelStatus::ok && peak.status != PixelStatus::biased) return r;
  std::array<float, kMaxReturns> phase{}, mass{};
  mese_returns(peak, r, phase);
  for (int k = 0; k < std::min<int>(r.returns, kMaxReturns); ++k)
    mass[k] = christoffel_mass<float>(work, phase[k]);
  mese_weights(mass, r);
  if (biased && r.status == PixelStatus::ok) r.status = PixelStatus::biased;
  return r;
}

void BatchSolver::mese_weights(const std::array<float, kMaxReturns>& mass,
                               PixelResult& r) const noexcept {
  // A density has no weight per return; what the moments do fix is the largest mass a return at
  // a peak can carry (the Christoffel function, christoffel.hpp): the direct return plus the
  // indirect light within the resolution 2π/(m+1) of it. That is direct (and plane k's weight);
  // the rest of b₀ is indirect.
  if (r.returns == 0) return;
  r.direct = std::clamp(mass[0], 0.0f, r.amplitude);
  r.indirect = std::max(r.amplitude - r.direct, 0.0f);
  for (int k = 1; k < std::min<int>(r.returns, kMaxReturns); ++k)
    r.further_weight[k - 1] = std::clamp(mass[k], 0.0f, r.amplitude);
}

void BatchSolver::mese_returns(const MeseRange<float>& peak, PixelResult& r,
                               std::array<float, kMaxReturns>& phase) const noexcept {
  // The peaks above the relative threshold (Sec. 5.3), ascending in phase (mese_range lists them
  // so): the first is the reported range, the next kMaxReturns − 1 are the further returns;
  // `phase` gets their phases [rad] (0 beyond `returns`) for mese_weights' Christoffel mass.
  r.range = peak.range_m;
  const float threshold = params_.relative_threshold * peak.max_density;
  // Branch-free compaction (whether a peak counts is data-dependent: a branch mispredicts): every
  // peak is stored at the next free slot, which advances only if it counts.
  std::array<float, kMaxOrder + 1> kept{};
  int above = 0;
  for (int k = 0; k < std::min(peak.peak_count, kMaxOrder); ++k) {
    kept[above] = peak.peak_phase[k];
    above += peak.peak_density_of[k] >= threshold;
  }
  phase[0] = above > 0 ? peak.phase_rad : 0.0f;
  for (int i = 1; i < kMaxReturns; ++i) {
    phase[i] = i < above ? kept[i] : 0.0f;
    r.further_range[i - 1] = phase[i] * meters_per_radian_;
  }
  r.returns = static_cast<std::uint8_t>(above);
}

namespace {

// Pixel p of SoA moments as b[0..m] in `b`; b₀ is real by definition (h is real), an imaginary
// part there is ignored.
std::span<const Complex<float>> gather_pixel(const std::array<std::span<const float>, kMaxSize>& re,
                                             const std::array<std::span<const float>, kMaxSize>& im,
                                             int size, std::size_t p,
                                             std::array<Complex<float>, kMaxSize>& b) noexcept {
  b[0] = Complex<float>(re[0][p], 0.0f);
  for (int j = 1; j < size; ++j) b[j] = Complex<float>(re[j][p], im[j][p]);
  return std::span<const Complex<float>>(b.data(), size);
}

/// The outputs of the pixels start.. of a tile, one output plane at a time, with guard_finite's
/// guard inside each loop (vectorised): each plane's emptiness is tested once per tile, each loop
/// is one store stream (per pixel, 15 branches and 15 scattered stores were ≈ 7 % of the MESE
/// path's time on the acceptance scenes). Plane 0 of the returns is the first return (range,
/// direct) where there is one; the further planes are 0 beyond `returns` already (PixelResult's
/// zero default).
void write_tile_output(const BatchOutputs& out, std::size_t start,
                       std::span<const PixelResult> results) noexcept {
  const std::size_t count = results.size();
  auto plane = [&](const auto& target, auto value) noexcept {
    if (target.empty()) return;
    auto* dst = target.data() + start;
    for (std::size_t i = 0; i < count; ++i) dst[i] = value(results[i]);
  };
  plane(out.range, [](const PixelResult& r) noexcept { return finite_or_zero(r.range); });
  plane(out.amplitude, [](const PixelResult& r) noexcept { return finite_or_zero(r.amplitude); });
  plane(out.direct, [](const PixelResult& r) noexcept { return finite_or_zero(r.direct); });
  plane(out.indirect, [](const PixelResult& r) noexcept { return finite_or_zero(r.indirect); });
  plane(out.returns, [](const PixelResult& r) noexcept { return r.returns; });
  plane(out.confidence, [](const PixelResult& r) noexcept {
    return std::clamp(finite_or_zero(r.confidence), 0.0f, 1.0f);
  });
  plane(out.status,
        [](const PixelResult& r) noexcept { return static_cast<std::uint8_t>(r.status); });
  plane(out.returns_range[0], [](const PixelResult& r) noexcept {
    return r.returns > 0 ? finite_or_zero(r.range) : 0.0f;
  });
  plane(out.returns_weight[0], [](const PixelResult& r) noexcept {
    return r.returns > 0 ? finite_or_zero(r.direct) : 0.0f;
  });
  for (int k = 1; k < kMaxReturns; ++k) {
    plane(out.returns_range[k],
          [k](const PixelResult& r) noexcept { return finite_or_zero(r.further_range[k - 1]); });
    plane(out.returns_weight[k],
          [k](const PixelResult& r) noexcept { return finite_or_zero(r.further_weight[k - 1]); });
  }
}

}  // namespace

float BatchSolver::bias_acceptance_shift() const noexcept {
  // ε·(1 − kBiasAcceptance) per unit b₀: the Prop. 1 test that accepts the calibration's biasing.
  return params_.relative_bias * float(1.0 - kBiasAcceptance);
}

void BatchSolver::mese_tile(const std::array<std::span<const float>, kMaxSize>& input_re,
                            const std::array<std::span<const float>, kMaxSize>& input_im,
                            std::span<PixelResult> results) const noexcept {
  // solve_mese for up to kMeseTilePixels pixels (without solve_pixel's confidence and finite
  // guard: finish()), reorganised so that the two O(m²) stages run 16 pixels per SIMD pass
  // (mese_prepare_batch, mese_range_fast_batch). Stack scratch: no allocation.
  constexpr std::size_t kTile = kMeseTilePixels;
  const int m = params_.m;
  const int size = m + 1;
  const std::size_t count = std::min(kTile, results.size());
  std::array<std::array<float, kTile>, kMaxSize> re_scratch;  // estimate_b0 only
  std::array<std::array<float, kTile>, kMaxSize> im_scratch;
  std::array<std::uint8_t, kTile> shifted_positive{};
  std::array<MeseModel<float>, kTile> models;
  std::array<Complex<float>, kMaxSize> b{};
  // (a) the moments the MESE sees: the caller's spans, or a copy with b₀ estimated.
  std::array<std::span<const float>, kMaxSize> re{}, im{};
  if (params_.estimate_b0) {
    std::array<Complex<float>, kMaxSize> work{};
    for (std::size_t i = 0; i < count; ++i) {
      std::copy_n(gather_pixel(input_re, input_im, size, i, b).begin(), size, work.begin());
      estimate_b0<float>(std::span<Complex<float>>(work.data(), size), params_.relative_bias);
      for (int j = 0; j < size; ++j) {
        re_scratch[j][i] = work[j].real();
        im_scratch[j][i] = work[j].imag();
      }
    }
    for (int j = 0; j < size; ++j) {
      re[j] = std::span<const float>(re_scratch[j].data(), count);
      im[j] = std::span<const float>(im_scratch[j].data(), count);
    }
  } else {
    for (int j = 0; j < size; ++j) {
      re[j] = input_re[j].first(count);
      if (j > 0) im[j] = input_im[j].first(count);
    }
  }
  // (b) Eq. 2 models and, in the same pass, whether B − (1 − kBiasAcceptance)·ε·b₀·I is positive
  // definite (biased already, by the calibration node or the data).
  const std::span<MeseModel<float>> tile_models(models.data(), count);
  const std::span<std::uint8_t> tile_shifted =
      params_.apply_bias ? std::span<std::uint8_t>(shifted_positive.data(), count)
                         : std::span<std::uint8_t>();
  mese_prepare_batch(m, re, im, bias_acceptance_shift(), tile_shifted, tile_models);
  mese_tile_solve(input_re, input_im, re, im, tile_models, tile_shifted, results.first(count));
}

void BatchSolver::mese_tile_solve(const std::array<std::span<const float>, kMaxSize>& input_re,
                                  const std::array<std::span<const float>, kMaxSize>& input_im,
                                  const std::array<std::span<const float>, kMaxSize>& re,
                                  const std::array<std::span<const float>, kMaxSize>& im,
                                  std::span<MeseModel<float>> models,
                                  std::span<const std::uint8_t> shifted_positive,
                                  std::span<PixelResult> results) const noexcept {
  // mese_tile after its mese_prepare_batch: `re`/`im` are the moments the MESE sees (b₀ estimated
  // or not), `input_*` the caller's (finite check), `models` and `shifted_positive` (empty: no
  // biasing) their batch preparation; biased pixels get their model re-prepared in place.
  constexpr std::size_t kTile = kMeseTilePixels;
  const int m = params_.m;
  const int size = m + 1;
  const std::size_t count = std::min(kTile, results.size());
  std::array<std::uint8_t, kTile> biased;
  std::array<std::uint8_t, kTile> skip;  // result already final (invalid, no signal, bad model)
  std::array<MeseRange<float>, kTile> ranges;
  std::array<Complex<float>, kMaxSize> b{};
  // Pixels whose λ_min ≥ ε·b₀ is not proven, gathered for one SIMD bias pass (bias_batch).
  std::array<std::array<Complex<float>, kMaxSize>, kTile> bias_pixels;
  std::array<BiasResult<float>, kTile> bias_results;
  std::array<std::uint16_t, kTile> bias_index;
  std::size_t to_bias = 0;
  for (std::size_t i = 0; i < count; ++i) {
    PixelResult& r = results[i];
    r = PixelResult{};
    skip[i] = 1;
    biased[i] = 0;
    if (!all_finite(gather_pixel(input_re, input_im, size, i, b))) {
      r.status = PixelStatus::invalid_measurement;  // as solve_pixel, before any method
      continue;
    }
    // (c) the no-signal test of solve_mese on the (estimated) b₀.
    const float b0 = re[0][i];
    if (!(b0 > params_.min_amplitude) || !(b0 > 0.0f)) {
      r.status = PixelStatus::no_signal;
      continue;
    }
    r.amplitude = b0;
    skip[i] = 0;  // decided after (d)
    // (d) Sec. 4.3: bias only where λ_min ≥ ε·b₀ is not proven, neither by the Levinson test of
    // the batch pass nor by solve_mese's O(m) bound λ_min ≥ q₀/(Σ|q_k|)²: the same two proofs
    // as solve_mese, so the same pixels are biased.
    const MeseModel<float>& model = models[i];
    if (params_.apply_bias && !shifted_positive[i]) {
      bool proven = false;
      if (model.status == PixelStatus::ok) {
        proven = mese_bound_proves_bias(model, params_.relative_bias);
      }
      if (!proven) {
        auto& work = bias_pixels[to_bias];
        for (int j = 0; j < size; ++j) work[j] = Complex<float>(re[j][i], j > 0 ? im[j][i] : 0.0f);
        bias_index[to_bias++] = static_cast<std::uint16_t>(i);
      }
    }
  }
  bias_batch(m, std::span<std::array<Complex<float>, kMaxSize>>(bias_pixels.data(), to_bias),
             params_.relative_bias, params_.bias_mode,
             std::span<BiasResult<float>>(bias_results.data(), to_bias));
  for (std::size_t k = 0; k < to_bias; ++k) {
    const std::size_t i = bias_index[k];
    if (bias_results[k].changed) {
      biased[i] = 1;
      models[i] = mese_prepare<float>(std::span<const Complex<float>>(bias_pixels[k].data(), size));
    }
    results[i].amplitude = bias_pixels[k][0].real();
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (skip[i]) continue;
    const MeseModel<float>& model = models[i];
    if (model.status != PixelStatus::ok && model.status != PixelStatus::biased) {
      results[i].status = model.status;
      skip[i] = 1;
    }
  }
  // (e) first peaks, the minima of consecutive pixels sharing SIMD lanes.
  mese_range_fast_batch(models.first(count), mese_range_options_,
                        std::span<MeseRange<float>>(ranges.data(), count));
  // (f) as solve_mese: range, peaks above the threshold (their phases into the planes of (g)),
  // biased status.
  std::array<std::array<float, kTile>, kMaxReturns> phase_planes;
  std::array<std::array<float, kTile>, kMaxReturns> mass_planes;
  std::array<std::array<std::uint8_t, kTile>, kMaxReturns> want_planes;
  for (std::size_t i = 0; i < count; ++i) {
    for (int k = 0; k < kMaxReturns; ++k) {
      want_planes[k][i] = 0;
      phase_planes[k][i] = 0.0f;
    }
    if (skip[i]) continue;
    PixelResult& r = results[i];
    const MeseRange<float>& peak = ranges[i];
    r.status = peak.status;
    if (peak.status != PixelStatus::ok && peak.status != PixelStatus::biased) continue;
    std::array<float, kMaxReturns> phase;
    mese_returns(peak, r, phase);
    for (int k = 0; k < kMaxReturns; ++k) {
      phase_planes[k][i] = phase[k];
      want_planes[k][i] = k < r.returns;
    }
    if (biased[i] && r.status == PixelStatus::ok) r.status = PixelStatus::biased;
  }
  // (g) as solve_mese: direct and the further weights, the Christoffel mass at each return, on
  // the moments the MESE saw (the biased ones where (d) biased), 16 pixels per SIMD pass.
  std::array<std::span<const float>, kMaxSize> seen_re = re, seen_im = im;
  std::array<std::array<float, kTile>, kMaxSize> biased_re, biased_im;
  if (to_bias > 0) {
    for (int j = 0; j < size; ++j) {
      std::copy_n(re[j].data(), count, biased_re[j].data());
      if (j > 0) std::copy_n(im[j].data(), count, biased_im[j].data());
      for (std::size_t k = 0; k < to_bias; ++k) {
        biased_re[j][bias_index[k]] = bias_pixels[k][j].real();
        if (j > 0) biased_im[j][bias_index[k]] = bias_pixels[k][j].imag();
      }
      seen_re[j] = std::span<const float>(biased_re[j].data(), count);
      seen_im[j] = j > 0 ? std::span<const float>(biased_im[j].data(), count) : im[j];
    }
  }
  for (int j = 0; j < size; ++j) seen_re[j] = seen_re[j].first(count);
  for (int j = 1; j < size; ++j) seen_im[j] = seen_im[j].first(count);
  std::array<std::span<const float>, kMaxReturns> phase_spans;
  std::array<std::span<const std::uint8_t>, kMaxReturns> want_spans;
  std::array<std::span<float>, kMaxReturns> mass_spans;
  for (int k = 0; k < kMaxReturns; ++k) {
    phase_spans[k] = std::span<const float>(phase_planes[k].data(), count);
    want_spans[k] = std::span<const std::uint8_t>(want_planes[k].data(), count);
    mass_spans[k] = std::span<float>(mass_planes[k].data(), count);
  }
  christoffel_mass_batch(m, seen_re, seen_im, phase_spans, want_spans, mass_spans);
  for (std::size_t i = 0; i < count; ++i) {
    if (skip[i]) continue;
    std::array<float, kMaxReturns> mass;
    for (int k = 0; k < kMaxReturns; ++k) mass[k] = mass_planes[k][i];
    mese_weights(mass, results[i]);
  }
}

void BatchSolver::run_mese(const MomentSpans& moments, std::size_t n,
                           const BatchOutputs& out) const noexcept {
  constexpr std::size_t kTile = kMeseTilePixels;
  const int size = params_.m + 1;
  std::array<PixelResult, kTile> results;
  for (std::size_t start = 0; start < n; start += kTile) {
    const std::size_t count = std::min(kTile, n - start);
    std::array<std::span<const float>, kMaxSize> re{}, im{};
    for (int j = 0; j < size; ++j) {
      re[j] = moments.re[j].subspan(start, count);
      if (j > 0) im[j] = moments.im[j].subspan(start, count);
    }
    mese_tile(re, im, std::span<PixelResult>(results.data(), count));
    confidence_tile(re, im, std::span<PixelResult>(results.data(), count));
    write_tile_output(out, start, std::span<const PixelResult>(results.data(), count));
  }
}

void BatchSolver::run_pisarenko(const MomentSpans& moments, std::size_t n,
                                const BatchOutputs& out) const noexcept {
  // solve_pixel per pixel, except that the estimates of a tile come from pisarenko_fast_batch
  // (the same solve as solve_pisarenko's pisarenko_fast, 16 pixels per SIMD pass). The moments
  // are gathered into tile scratch (b₀'s imaginary part dropped as in run(); estimate_b0 applied
  // as solve_pisarenko does).
  constexpr std::size_t kTile = kMeseTilePixels;
  const int size = params_.m + 1;
  std::array<std::array<float, kTile>, kMaxSize> re_scratch;
  std::array<std::array<float, kTile>, kMaxSize> im_scratch;
  std::array<PisarenkoResult<float>, kTile> fits;
  std::array<bool, kTile> finite{};
  std::array<Complex<float>, kMaxSize> b{};
  std::array<Complex<float>, kMaxSize> work{};
  for (std::size_t start = 0; start < n; start += kTile) {
    const std::size_t count = std::min(kTile, n - start);
    std::array<std::span<const float>, kMaxSize> re{}, im{};
    for (int j = 0; j < size; ++j) {
      re[j] = moments.re[j].subspan(start, count);
      if (j > 0) im[j] = moments.im[j].subspan(start, count);
    }
    for (std::size_t i = 0; i < count; ++i) {
      std::copy_n(gather_pixel(re, im, size, i, b).begin(), size, work.begin());
      finite[i] = all_finite(std::span<const Complex<float>>(work.data(), size));
      if (finite[i] && params_.estimate_b0)
        estimate_b0<float>(std::span<Complex<float>>(work.data(), size), params_.relative_bias);
      for (int j = 0; j < size; ++j) {
        re_scratch[j][i] = work[j].real();
        im_scratch[j][i] = work[j].imag();
      }
    }
    std::array<std::span<const float>, kMaxSize> tile_re{}, tile_im{};
    for (int j = 0; j < size; ++j) {
      tile_re[j] = std::span<const float>(re_scratch[j].data(), count);
      tile_im[j] = std::span<const float>(im_scratch[j].data(), count);
    }
    pisarenko_fast_batch(params_.m, tile_re, tile_im,
                         std::span<PisarenkoResult<float>>(fits.data(), count), pisarenko_options_);
    std::array<PixelResult, kTile> results;
    for (std::size_t i = 0; i < count; ++i) {
      PixelResult& r = results[i];
      r = PixelResult{};
      if (finite[i])
        r = first_return_of(fits[i]);
      else
        r.status = PixelStatus::invalid_measurement;  // solve_pixel's finite check
    }
    confidence_tile(re, im, std::span<PixelResult>(results.data(), count));
    write_tile_output(out, start, std::span<const PixelResult>(results.data(), count));
  }
}

void BatchSolver::run_adaptive(const MomentSpans& moments, std::size_t n,
                               const BatchOutputs& out) const noexcept {
  // solve_adaptive per pixel, except that (1) the pixels adaptive_screen proves MESE-bound skip
  // select_model (same decision, adaptive_screen.hpp), and (2) the MESE pixels of a tile are
  // gathered (SoA) and take the MESE batch path together, reusing the screen's batch models
  // where the MESE sees the same moments (no estimate_b0).
  constexpr std::size_t kTile = kMeseTilePixels;
  const int m = params_.m;
  const int size = m + 1;
  const bool screen = m >= 2 && max_sparse_returns_ < m;
  const bool reuse_models = screen && !params_.estimate_b0;
  const AdaptiveScreenOptions screen_options{
      .m = m,
      .max_sparse_returns = max_sparse_returns_,
      .noise_sigma = float(params_.noise_sigma * std::numbers::sqrt2)};  // decide_model's σ
  std::array<PixelResult, kTile> results;
  std::array<PixelResult, kTile> diffuse_results;
  std::array<PixelStatus, kTile> diffuse_decision_status;
  std::array<std::uint16_t, kTile> diffuse_index;
  std::array<std::array<float, kTile>, kMaxSize> diffuse_re;
  std::array<std::array<float, kTile>, kMaxSize> diffuse_im;
  std::array<MeseModel<float>, kTile> models;  // of the tile, then compacted to the MESE pixels
  std::array<std::uint8_t, kTile> shifted_positive{};
  std::array<std::uint8_t, kTile> to_mese{};
  std::array<Complex<float>, kMaxSize> b{};
  for (std::size_t start = 0; start < n; start += kTile) {
    const std::size_t count = std::min(kTile, n - start);
    std::array<std::span<const float>, kMaxSize> re{}, im{};
    for (int j = 0; j < size; ++j) {
      re[j] = moments.re[j].subspan(start, count);
      if (j > 0) im[j] = moments.im[j].subspan(start, count);
    }
    const std::span<MeseModel<float>> tile_models(models.data(), count);
    const std::span<std::uint8_t> tile_shifted =
        params_.apply_bias ? std::span<std::uint8_t>(shifted_positive.data(), count)
                           : std::span<std::uint8_t>();
    if (screen) {
      mese_prepare_batch(m, re, im, bias_acceptance_shift(), tile_shifted, tile_models);
      adaptive_screen(screen_options, re, im, tile_models,
                      std::span<std::uint8_t>(to_mese.data(), count));
    }
    std::size_t diffuse = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const auto pixel = gather_pixel(re, im, size, i, b);
      if (!all_finite(pixel)) {
        results[i] = PixelResult{};
        results[i].status = PixelStatus::invalid_measurement;
        continue;
      }
      PixelStatus decision_status = PixelStatus::ok;
      bool mese = screen && to_mese[i];
      if (!mese) {
        const ModelDecision<float> decision = decide_model(pixel);
        mese = decision.model == SceneModel::diffuse ||
               (decision.model == SceneModel::sparse && decision.returns > max_sparse_returns_);
        if (!mese) {
          results[i] = adaptive_result(pixel, decision, PixelResult{});
          continue;
        }
        decision_status = decision.status;
      }
      diffuse_index[diffuse] = static_cast<std::uint16_t>(i);
      diffuse_decision_status[diffuse] = decision_status;
      ++diffuse;
    }
    if (diffuse == count) {
      // Every pixel of the tile is MESE-bound (the common case at m = 3, where the screen
      // decides 97–100 %): the tile's own spans and models, no compaction copies, and the
      // results are solved in place (adaptive_result's diffuse case below, without its copies).
      const std::span<PixelResult> tile_results(results.data(), count);
      if (reuse_models)
        mese_tile_solve(re, im, re, im, tile_models, tile_shifted, tile_results);
      else
        mese_tile(re, im, tile_results);
      for (std::size_t i = 0; i < count; ++i)
        hand_over_decision(diffuse_decision_status[i], results[i]);
    } else if (diffuse > 0) {
      const std::span<PixelResult> dres(diffuse_results.data(), diffuse);
      // Compact the MESE pixels (SoA) and their models; diffuse_index[k] ≥ k, so in place.
      for (std::size_t k = 0; k < diffuse; ++k) {
        const std::size_t i = diffuse_index[k];
        const auto pixel = gather_pixel(re, im, size, i, b);
        for (int j = 0; j < size; ++j) {
          diffuse_re[j][k] = pixel[j].real();
          diffuse_im[j][k] = pixel[j].imag();
        }
        if (reuse_models && k != i) {
          models[k] = models[i];
          shifted_positive[k] = shifted_positive[i];
        }
      }
      std::array<std::span<const float>, kMaxSize> dre{}, dim{};
      for (int j = 0; j < size; ++j) {
        dre[j] = std::span<const float>(diffuse_re[j].data(), diffuse);
        dim[j] = std::span<const float>(diffuse_im[j].data(), diffuse);
      }
      if (reuse_models) {
        mese_tile_solve(dre, dim, dre, dim, tile_models.first(diffuse),
                        params_.apply_bias ? tile_shifted.first(diffuse) : tile_shifted, dres);
      } else {
        mese_tile(dre, dim, dres);
      }
      ModelDecision<float> decision;
      decision.model = SceneModel::diffuse;
      for (std::size_t k = 0; k < diffuse; ++k) {
        decision.status = diffuse_decision_status[k];
        results[diffuse_index[k]] = adaptive_result({}, decision, diffuse_results[k]);
      }
    }
    confidence_tile(re, im, std::span<PixelResult>(results.data(), count));
    write_tile_output(out, start, std::span<const PixelResult>(results.data(), count));
  }
}

void BatchSolver::run_per_pixel(const MomentSpans& moments, std::size_t n,
                                const BatchOutputs& out) const noexcept {
  // naive, two_frequency, two_dirac: solve_pixel per pixel, confidence per tile (SIMD; a no-op
  // when off), outputs and the finite guard per tile.
  constexpr std::size_t kTile = kMeseTilePixels;
  const int size = params_.m + 1;
  std::array<PixelResult, kTile> results;
  std::array<Complex<float>, kMaxSize> b{};
  for (std::size_t start = 0; start < n; start += kTile) {
    const std::size_t count = std::min(kTile, n - start);
    std::array<std::span<const float>, kMaxSize> re{}, im{};
    for (int j = 0; j < size; ++j) {
      re[j] = moments.re[j].subspan(start, count);
      if (j > 0) im[j] = moments.im[j].subspan(start, count);
    }
    for (std::size_t i = 0; i < count; ++i)
      results[i] = solve_unfinished(gather_pixel(re, im, size, i, b));
    confidence_tile(re, im, std::span<PixelResult>(results.data(), count));
    write_tile_output(out, start, std::span<const PixelResult>(results.data(), count));
  }
}

void BatchSolver::confidence_tile(const std::array<std::span<const float>, kMaxSize>& re,
                                  const std::array<std::span<const float>, kMaxSize>& im,
                                  std::span<PixelResult> results) const noexcept {
  // confidence_at for the pixels of a tile that want it (finish's rule), 16 per SIMD pass
  // (smoothed_confidence_batch); pixels whose moments are not biased yet (λ_min < (1 −
  // kBiasAcceptance)·ε·b₀) are biased inside that pass (ConfidenceBiasing: bias_batch, 16 per
  // pass), with confidence_at's result, so no pixel falls back to the scalar path.
  if (!params_.compute_confidence) return;
  constexpr std::size_t kTile = kMeseTilePixels;
  const int size = params_.m + 1;
  const std::size_t count = std::min(kTile, results.size());
  std::array<std::array<float, kTile>, kMaxSize> gre, gim;
  std::array<float, kTile> phase, confidence;
  std::array<std::uint8_t, kTile> not_proven;
  std::array<std::uint16_t, kTile> index;
  std::array<Complex<float>, kMaxSize> b{};
  std::size_t k = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (!wants_confidence(results[i])) continue;
    const auto pixel = gather_pixel(re, im, size, i, b);
    if (!all_finite(pixel)) continue;
    for (int j = 0; j < size; ++j) {
      gre[j][k] = pixel[j].real();
      gim[j][k] = pixel[j].imag();
    }
    phase[k] = results[i].range / meters_per_radian_;
    index[k++] = static_cast<std::uint16_t>(i);
  }
  if (k == 0) return;
  std::array<std::span<const float>, kMaxSize> sre{}, sim{};
  for (int j = 0; j < size; ++j) {
    sre[j] = std::span<const float>(gre[j].data(), k);
    sim[j] = std::span<const float>(gim[j].data(), k);
  }
  smoothed_confidence_batch(
      params_.m, sre, sim, std::span<const float>(phase.data(), k), params_.confidence_poisson_r,
      bias_acceptance_shift(), ConfidenceBiasing{params_.relative_bias, params_.bias_mode},
      std::span<float>(confidence.data(), k), std::span<std::uint8_t>(not_proven.data(), k));
  for (std::size_t q = 0; q < k; ++q) results[index[q]].confidence = confidence[q];
}

bool BatchSolver::wants_confidence(const PixelResult& result) const noexcept {
  return params_.compute_confidence && result.returns > 0 &&
         (result.status == PixelStatus::ok || result.status == PixelStatus::biased ||
          result.status == PixelStatus::merged_returns);
}

PixelResult BatchSolver::solve_pisarenko(std::span<const Complex<float>> b) const noexcept {
  std::array<Complex<float>, kMaxSize> moments{};
  std::copy(b.begin(), b.end(), moments.begin());
  const std::span<Complex<float>> work(moments.data(), b.size());
  if (params_.estimate_b0) estimate_b0<float>(work, params_.relative_bias);
  const PisarenkoResult<float> fit = pisarenko_fast(work, pisarenko_options_);
  return first_return_of(fit);
}

PixelResult BatchSolver::first_return_of(const PisarenkoResult<float>& fit) const noexcept {
  // Sec. 5.1 (B's pisarenko_range): direct = first return whose weight is above the relative
  // threshold, indirect = the sum of the other weights.
  const PisarenkoRange<float> first = pisarenko_range<float>(fit, pisarenko_range_options_);
  PixelResult r;
  r.status = first.status;
  if (first.direct_index < 0) return r;
  r.range = first.range_m;
  r.amplitude = first.direct;
  r.direct = first.direct;
  r.indirect = first.indirect;
  // Returns at or above the threshold (the ones a consumer would draw), ascending in phase
  // (pisarenko lists them so): the direct one is the first (pisarenko_range's rule, the same
  // threshold), the next kMaxReturns − 1 others are the further returns, Eq. 4 weights.
  const int count = std::clamp(fit.count, 0, kMaxOrder);
  float strongest = 0;
  for (int k = 0; k < count; ++k) strongest = std::max(strongest, fit.weight[k]);
  const float threshold = params_.relative_threshold * strongest;
  // Branch-free compaction as in mese_returns.
  std::array<float, kMaxOrder + 1> range{}, weight{};
  int above = 0, further = 0;
  for (int k = 0; k < count; ++k) {
    const bool counts = (fit.weight[k] > 0.0f) & (fit.weight[k] >= threshold);
    range[further] = fit.phase[k] * meters_per_radian_;
    weight[further] = fit.weight[k];
    above += counts;
    further += counts & (k != first.direct_index);
  }
  for (int i = 0; i < kMaxReturns - 1; ++i) {
    r.further_range[i] = i < further ? range[i] : 0.0f;
    r.further_weight[i] = i < further ? weight[i] : 0.0f;
  }
  r.returns = static_cast<std::uint8_t>(above);
  return r;
}

float BatchSolver::confidence_at(std::span<const Complex<float>> b,
                                 float phase_rad) const noexcept {
  // Sec. 5.2: every non-negative h with these moments has its Poisson-smoothed density at the
  // reported phase inside [lower, upper]; lower/upper → 1 when the data pins it down (sparse
  // truth), → (1−r)²/(1+r)² when it allows anything. Bounds need B positive definite, so they are
  // taken on the biased moments (λ_min ≥ ε·b₀).
  std::array<Complex<float>, kMaxSize> moments{};
  std::copy(b.begin(), b.end(), moments.begin());
  const std::span<Complex<float>> work(moments.data(), b.size());
  if (!(work[0].real() > 0.0f)) return 0.0f;
  if (!levinson_shifted<float>(work, bias_acceptance_shift() * work[0].real()).positive_definite)
    bias<float>(work, params_.relative_bias, params_.bias_mode);
  const SmoothedBoundsModel<float> model =
      smoothed_bounds_prepare<float>(work, params_.confidence_poisson_r);
  if (model.status != PixelStatus::ok) return 0.0f;
  const SmoothedBounds<float> bounds = smoothed_bounds<float>(model, phase_rad);
  if (!(bounds.upper > 0.0f) || !(bounds.lower >= 0.0f)) return 0.0f;
  return std::clamp(bounds.lower / bounds.upper, 0.0f, 1.0f);
}

ModelDecision<float> BatchSolver::decide_model(std::span<const Complex<float>> b) const noexcept {
  // "Model no more than a scene needs": the cheapest model that explains the data within the
  // noise (A's select_model, from the Toeplitz spectrum).
  ModelSelectionOptions<float> options;
  // BatchParams::noise_sigma is per real component; select_model wants σ² = E|n_j|².
  options.noise_sigma = float(params_.noise_sigma * std::numbers::sqrt2);
  // Fits of more than K_max returns are never kept: select_model stops as soon as it proves
  // none of ≤ K_max can be tested (model_selection.hpp, max_returns).
  options.max_returns = max_sparse_returns_;
  options.eigen_tolerance = 1e-3f;  // λ_min to 1e-3·η, not to the float floor (≈ 20 % at m = 4)
  return select_model<float>(b, options);
}

PixelResult BatchSolver::solve_adaptive(std::span<const Complex<float>> b) const noexcept {
  ModelDecision<float> decision = decide_model(b);
  // Policy: sparse with more than max_sparse_returns_ returns (fewer than 4 real degrees of
  // freedom in the χ² test at the default) is solved as diffuse.
  if (decision.model == SceneModel::sparse && decision.returns > max_sparse_returns_)
    decision.model = SceneModel::diffuse;
  return adaptive_result(b, decision,
                         decision.model == SceneModel::diffuse ? solve_mese(b) : PixelResult{});
}

PixelResult BatchSolver::adaptive_result(std::span<const Complex<float>> b,
                                         const ModelDecision<float>& decision,
                                         const PixelResult& diffuse_result) const noexcept {
  // The decided model's range; `diffuse_result` is solve_mese(b) (or its batch equivalent) and
  // is only used for diffuse pixels, `b` only for the others.
  PixelResult r;
  switch (decision.model) {
    case SceneModel::no_signal:
      r.status = PixelStatus::no_signal;
      return r;
    case SceneModel::single_return: {
      // One Dirac (+ uniform): b_j = w e^{ijφ} for j ≥ 1, so arg b₁ is exact and cheapest.
      r = from_estimate(naive_range(b[1], params_.base_frequency_hz, params_.min_amplitude));
      break;
    }
    case SceneModel::sparse:
      // A's hand-over: the accepted K-return fit, or the K-return Pisarenko at the decision's
      // λ_min and kernel shift — no second eigen solve.
      if (decision.fit.count > 0) {
        r = first_return_of(decision.fit);
      } else {
        r = first_return_of(pisarenko_fit<float>(b, decision.lambda_min, decision.kernel_shift,
                                                 decision.returns, pisarenko_fit_options_));
      }
      break;
    case SceneModel::diffuse:
      r = diffuse_result;
      break;
  }
  hand_over_decision(decision.status, r);
  return r;
}

}  // namespace tofpipe::core
