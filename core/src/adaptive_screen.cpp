// Screening of adaptive's model selection (derivation in adaptive_screen.hpp).
#include "tofpipe/core/adaptive_screen.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <tuple>

#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

namespace {

/// x finite, as a comparison the vectorizer takes (std::isfinite is a per-lane call for it).
inline bool finite(float x) noexcept {
  return std::abs(x) <= std::numeric_limits<float>::max();
}

/// The screen for K_max = 1 (n = 2; the live setting): the gap test with L = b₀ − |b₁| (λ_min of
/// the 2×2 section) and the one-Dirac residual floor, without branches, so that GCC vectorizes it
/// over pixels. K_max ≥ 2 takes the scalar loop in adaptive_screen (a Levinson run per pixel).
template <int M>
void screen_one_return(const std::array<std::span<const float>, kMaxSize>& re,
                       const std::array<std::span<const float>, kMaxSize>& im,
                       std::span<const MeseModel<float>> models, std::span<std::uint8_t> to_mese,
                       float given, float no_signal_factor, float gap_per_sigma,
                       float tau_per_sigma2) noexcept {
  constexpr float eps = std::numeric_limits<float>::epsilon();
  constexpr std::size_t kChunk = 64;
  const std::size_t count = to_mese.size();
  // What the test needs of each model (p₀, ‖p‖², status), gathered first: the models are 232-byte
  // structs, and with their loads in the arithmetic loop GCC kept it scalar.
  alignas(64) std::array<float, kChunk> p0s, p_norm2s, model_ok;
  for (std::size_t begin = 0; begin < count; begin += kChunk) {
    const std::size_t n = std::min(kChunk, count - begin);
    for (std::size_t i = 0; i < n; ++i) {
      const MeseModel<float>& model = models[begin + i];
      float p_norm2 = 0;
      for (int k = 0; k <= M; ++k) p_norm2 += std::norm(model.p[k]);
      p0s[i] = model.p[0].real();
      p_norm2s[i] = p_norm2;
      model_ok[i] = model.status == PixelStatus::ok ? 1.0f : 0.0f;
    }
    // im[0] may be empty (BatchSolver passes none): no pointer into it is formed.
    std::array<const float*, M + 1> r{}, q{};
    r[0] = re[0].data() + begin;
    for (int j = 1; j <= M; ++j) {
      r[j] = re[j].data() + begin;
      q[j] = im[j].data() + begin;
    }
    std::uint8_t* out = to_mese.data() + begin;
    for (std::size_t i = 0; i < n; ++i) {
      const float b0 = r[0][i];
      const float p0 = p0s[i];
      std::array<float, M + 1> a2;  // |b_j|²
      for (int j = 1; j <= M; ++j) a2[j] = r[j][i] * r[j][i] + q[j][i] * q[j][i];
      float scale = b0;
      for (int j = 1; j <= M; ++j) scale += 2.0f * std::sqrt(a2[j]);
      const float sigma = std::max(given, 100.0f * eps * scale);
      const bool signal = (model_ok[i] > 0.0f) & (p0 > 0.0f) & (b0 > 0.0f) & finite(scale) &
                          (b0 > 1.001f * no_signal_factor * sigma);
      // U: the Rayleigh quotient of B at q = B⁻¹e₀, q*Bq / q*q = q₀ / ‖q‖² ≥ λ_min(B), written
      // with the MESE's dimensionless p = b₀q (‖q‖² of a ×1e30 pixel underflows in float).
      const float lower = b0 - std::sqrt(a2[1]);
      const float upper = b0 * (p0 / p_norm2s[i]);
      const float needed = 1.001f * gap_per_sigma * sigma + 1e-5f * scale;
      const bool gap = finite(lower) & finite(upper) & (lower - upper > needed);
      // One Dirac: min over w ≥ 0, φ of Σ|b_j − w e^{ijφ}|² = Σ|b_j|² − max_φ(Re P(φ))²/m,
      // P(φ) = Σ b_j e^{−ijφ}, and |P| ≤ Σ|b_j|.
      float sum = 0, sum2 = 0;
      for (int j = 1; j <= M; ++j) {
        sum2 += a2[j];
        sum += std::sqrt(a2[j]);
      }
      const float residual_floor = sum2 - sum * sum / float(M);
      const bool residual =
          residual_floor > 1.001f * tau_per_sigma2 * sigma * sigma + 1e-6f * scale * scale;
      out[i] = std::uint8_t(signal & (gap | residual));
    }
  }
}

}  // namespace

bool adaptive_screen(const AdaptiveScreenOptions& options,
                     const std::array<std::span<const float>, kMaxSize>& re,
                     const std::array<std::span<const float>, kMaxSize>& im,
                     std::span<const MeseModel<float>> models,
                     std::span<std::uint8_t> to_mese) noexcept {
  const int m = options.m;
  const std::size_t count = to_mese.size();
  if (m < 1 || m > kMaxOrder || models.size() != count) return false;
  for (int j = 0; j <= m; ++j)
    if (re[j].size() != count || (j > 0 && im[j].size() != count)) return false;
  const int k_max = options.max_sparse_returns;
  if (m < 2 || k_max < 1 || k_max >= m) {
    // K_max ≥ m: "sparse with m returns" (B on the PSD boundary) is kept, which needs λ_min(B)
    // itself; m = 1: nothing to screen.
    std::fill(to_mese.begin(), to_mese.end(), std::uint8_t(0));
    return true;
  }
  const int n = k_max + 1;  // section whose λ_min a K_max-Dirac fit pins to u within ‖R_n‖
  // ‖c‖ of the residual-to-gap bound: c_j = 2 (‖R‖) + {1 if n = 2, else 2} for j < n (‖R_n‖).
  float c2 = 0;
  for (int j = 1; j <= m; ++j) {
    const float c = 2.0f + (j < n ? (n == 2 ? 1.0f : 2.0f) : 0.0f);
    c2 += c * c;
  }
  // Largest acceptance threshold of select_model: order 1, ν = 2(m − 1) (per σ²).
  const float dof = float(2 * (m - 1));
  const float tau_per_sigma2 = 0.5f * (dof + options.fit_sigmas * std::sqrt(2.0f * dof));
  const float gap_per_sigma = std::sqrt(c2 * tau_per_sigma2);
  constexpr float eps = std::numeric_limits<float>::epsilon();
  const float given = std::isfinite(options.noise_sigma) ? std::abs(options.noise_sigma) : 0.0f;
  if (k_max == 1) {
    const auto args = std::tuple(std::cref(re), std::cref(im), models, to_mese, given,
                                 options.no_signal_factor, gap_per_sigma, tau_per_sigma2);
    switch (m) {  // 2 ≤ m ≤ kMaxOrder here
      case 2:
        std::apply(screen_one_return<2>, args);
        break;
      case 3:
        std::apply(screen_one_return<3>, args);
        break;
      case 4:
        std::apply(screen_one_return<4>, args);
        break;
      case 5:
        std::apply(screen_one_return<5>, args);
        break;
      case 6:
        std::apply(screen_one_return<6>, args);
        break;
      case 7:
        std::apply(screen_one_return<7>, args);
        break;
      default:
        std::apply(screen_one_return<8>, args);
        break;
    }
    return true;
  }
  static_assert(kMaxOrder == 8);

  // K_max ≥ 2 (n ≥ 3): L from the trace of B_n⁻¹.

  for (std::size_t p = 0; p < count; ++p) {
    std::uint8_t decided = 0;
    const MeseModel<float>& model = models[p];
    const float b0 = re[0][p];
    if (model.status == PixelStatus::ok && model.p[0].real() > 0.0f && b0 > 0.0f) {
      // |b_j| as sqrt(re² + im²), not std::hypot (a libm call, ≈ 4 % of the range node at m = 3):
      // the two differ by an ulp, far inside the margins below, and a square that overflows
      // makes scale or lower non-finite, which decides nothing (select_model runs).
      const auto magnitude = [&](int j) {
        return std::sqrt(re[j][p] * re[j][p] + im[j][p] * im[j][p]);
      };
      float scale = b0;
      for (int j = 1; j <= m; ++j) scale += 2.0f * magnitude(j);
      // select_model's σ (its floor for noise-free callers) and no-signal test, with margin.
      const float sigma = std::max(given, 100.0f * eps * scale);
      if (std::isfinite(scale) && b0 > 1.001f * options.no_signal_factor * sigma) {
        float lower = -std::numeric_limits<float>::infinity();
        std::array<Complex<float>, kMaxSize> b{};
        b[0] = Complex<float>(b0, 0.0f);
        for (int j = 1; j < n; ++j) b[j] = Complex<float>(re[j][p], im[j][p]);
        const Levinson<float> lev =
            levinson_shifted<float>(std::span<const Complex<float>>(b.data(), n), 0.0f);
        if (lev.positive_definite) {
          float trace = 0;  // tr(B_n⁻¹) = Σ_k ‖a_k‖² / E_k
          for (int k = 0; k < n; ++k) trace += lev.predictor_norm2[k] / lev.prediction_error[k];
          if (trace > 0.0f && std::isfinite(trace)) lower = 1.0f / trace;
        }
        // U: the Rayleigh quotient of B at q = B⁻¹e₀, q*Bq / q*q = q₀ / ‖q‖² ≥ λ_min(B)
        // (≤ E_m = 1/q₀, the prediction error, since q₀² ≤ ‖q‖²).
        // Written with the MESE's dimensionless p = b₀q (q₀/‖q‖² = b₀p₀/‖p‖²): ‖q‖² of a
        // ×1e30 pixel underflows in float, ‖p‖² does not.
        float p_norm2 = 0;
        for (int k = 0; k <= m; ++k) p_norm2 += std::norm(model.p[k]);
        const float upper = b0 * (model.p[0].real() / p_norm2);
        // Margin: 1e-3 relative on the bound, 1e-5·scale for the float rounding of L, U and of
        // select_model's own residual (≈ 100 ε relative to ‖B‖ ≤ scale).
        const float needed = 1.001f * gap_per_sigma * sigma + 1e-5f * scale;
        decided = std::isfinite(lower) && std::isfinite(upper) && lower - upper > needed;
      }
    }
    to_mese[p] = decided;
  }
  return true;
}

}  // namespace tofpipe::core
