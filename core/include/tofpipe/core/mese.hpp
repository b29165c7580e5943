// Maximum entropy spectral estimate (MESE, seed 000, Theorem 1, Eq. 2).
//
//   h(φ) = (1/2π) · q₀ / |e₀ᵀ B⁻¹ s(φ)|²,   q = B⁻¹ e₀,  s_j(φ) = e^{+ijφ}
//
// B is Hermitian, so e₀ᵀB⁻¹s(φ) = Σ_k conj(q_k) e^{+ikφ} and the denominator is |Σ_k q_k
// e^{−ikφ}|².
//
// Scale invariance. The model is evaluated on the normalised moments b̃ = b / b₀ (B̃ = B / b₀,
// b̃₀ = 1): p = B̃⁻¹ e₀ = b₀ q is dimensionless with p₀ = 1/Ẽ_m ≥ 1, and
//
//   D̃(φ) = |Σ_k p_k e^{−ikφ}|² = b₀² |Σ_k q_k e^{−ikφ}|²,    h(φ) = scale / D̃(φ),  scale = b₀
//   p₀/(2π)
//        = r₀ + 2·Re Σ_{l=1}^{m} r_l e^{−ilφ},   r_l = Σ_k p_{k+l} conj(p_k)
//        = cos_coeff[0] + Σ_{l=1}^{m} (cos_coeff[l] cos lφ + sin_coeff[l] sin lφ)
//
// (cos_coeff[l] = 2 Re r_l, sin_coeff[l] = 2 Im r_l). Why: in original units |q|² scales as 1/b₀²,
// which leaves the float range for moments × 1e±20 (underflow to 0 or overflow to inf, then an
// inf density whose appearance depended on the optimiser's FMA contraction). With b̃ every
// intermediate of the Levinson recursion and of D̃ is O(1) … O(b₀/λ_min) whatever b₀ is, the
// densities come out as b₀ × a normalised density, in the units of b (MeseRangeTest
// FastPathsStayFiniteOnExtremeScales, b × 1e±30). mese_test checks that the moments of h
// reproduce b (Theorem 1), which pins the sign of the exponent.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"

namespace tofpipe::core {

/// Everything a MESE evaluation needs, computed once per pixel by mese_prepare (O(m²)).
template <class T>
struct MeseModel {
  int m = 0;  ///< order of the trig polynomial D (≤ kMaxOrder)
  PixelStatus status = PixelStatus::bad_parameter;
  T scale = 0;  ///< b₀ p₀ / (2π) = b₀² q₀ / (2π): h = scale / D̃  [units of b / rad]
  T total_mass = 0;  ///< b₀ (what H(2π) must reproduce)
  /// q = B⁻¹ e₀ [1 / units of b], q[0] = 1 / E_m > 0 (= p / b₀; for callers that need B⁻¹e₀)
  std::array<Complex<T>, kMaxSize> q{};
  /// p = B̃⁻¹ e₀ = b₀ q of the normalised moments b / b₀ (dimensionless, p[0] ≥ 1): what the
  /// density evaluations use, so they do not depend on the scale of b.
  std::array<Complex<T>, kMaxSize> p{};
  std::array<T, kMaxSize> cos_coeff{};  ///< D̃ = cos_coeff[0] + Σ cos_coeff[l] cos lφ + ...
  std::array<T, kMaxSize> sin_coeff{};  ///< ... + Σ sin_coeff[l] sin lφ   (sin_coeff[0] = 0)
};

/// Prepare the MESE of moments b[0..m] (1 ≤ m ≤ kMaxOrder). Status:
///   ok                   B positive definite (Prop. 1), model is Eq. 2;
///   invalid_measurement  B not positive definite (bias it first, toeplitz.hpp); the model is the
///                        bounded fallback "uniform density b₀/(2π)" (0 if b₀ ≤ 0);
///   no_signal            b₀ ≤ 0 or not finite; model is the zero density;
///   bad_parameter        b.size() − 1 outside 1..kMaxOrder; model is the zero density.
template <class T>
MeseModel<T> mese_prepare(std::span<const Complex<T>> b) noexcept;

/// mese_prepare<float> for many pixels (structure of arrays): pixel p has b_j = (re[j][p],
/// im[j][p]), j = 0..m (im[0] is ignored and may be empty). 16 pixels run through the Levinson
/// recursion together in SIMD lanes, which hides its division latency; each model equals
/// mese_prepare<float> of that pixel to float rounding (the same operations in the same order)
/// and has the same status (ok / no_signal / invalid_measurement). Returns false, writing
/// nothing, if m is outside 1..kMaxOrder or a span j ≤ m (j ≥ 1 for im) has a length other than
/// models.size(). Allocation-free.
bool mese_prepare_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                        const std::array<std::span<const float>, kMaxSize>& im,
                        std::span<MeseModel<float>> models) noexcept;

/// As above, plus the Proposition 1 test of B − ε·b₀·I per pixel (ε = relative_shift), run in the
/// same SIMD pass: shifted_positive[p] = 1 exactly when that matrix is positive definite, i.e.
/// λ_min(B) > ε·b₀, which is levinson_shifted<float>(b, ε·b₀).positive_definite (toeplitz.hpp), the
/// test that tells whether bias() would change the pixel; 0 without signal. shifted_positive must
/// be empty (no test) or have models.size() entries.
bool mese_prepare_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                        const std::array<std::span<const float>, kMaxSize>& im,
                        float relative_shift, std::span<std::uint8_t> shifted_positive,
                        std::span<MeseModel<float>> models) noexcept;

/// Biasing (Sec. 4.3, toeplitz.hpp `bias`) then mese_prepare: if λ_min(B) < relative_epsilon·b₀
/// the moments are modified minimally (copy; the caller's b is untouched) and the status is
/// `biased` instead of `ok`; a measurement that cannot be repaired keeps invalid_measurement.
template <class T>
MeseModel<T> mese_prepare_biased(std::span<const Complex<T>> b,
                                 T relative_epsilon = T(4e-3)) noexcept;

/// Reference evaluation of the normalised denominator D̃(φ) = |Σ_k p_k e^{−ikφ}|² = b₀² D(φ)
/// (complex Horner: accurate near the near-zeros of D̃ that make sharp peaks, unlike the cos/sin
/// series). h = model.scale / D̃.
template <class T>
T mese_denominator(const MeseModel<T>& model, T phase_rad) noexcept;

/// h(φ) of Eq. 2 [units of b / rad], straightforward scalar evaluation (reference path); finite
/// (at most the largest finite T) for every model mese_prepare returns.
template <class T>
T mese_density(const MeseModel<T>& model, T phase_rad) noexcept;

/// Dense evaluation of h on the N equispaced phases φ_n = 2π n / N, n = 0..N−1 (one transient
/// frame). The cos/sin tables are shared by all pixels, so they are built once here (allocates);
/// evaluation is allocation-free. Uses D(2π − φ) = C(φ) − S(φ) when D(φ) = C(φ) + S(φ), so one
/// pass over half the phases yields both halves.
template <class T>
class MeseFrameEvaluator {
 public:
  /// Throws std::invalid_argument if sample_count < 2.
  explicit MeseFrameEvaluator(int sample_count);

  int sample_count() const noexcept { return sample_count_; }
  /// φ_n [rad].
  T phase(int n) const noexcept;

  /// density.size() must equal sample_count(); returns false (writing nothing) otherwise.
  bool evaluate(const MeseModel<T>& model, std::span<T> density) const noexcept;

  /// Many pixels: densities is pixel-major, models.size() · sample_count() values.
  bool evaluate_batch(std::span<const MeseModel<T>> models, std::span<T> densities) const noexcept;

 private:
  int sample_count_ = 0;
  int half_ = 0;        ///< phases n = 0..half_ are computed directly, the rest by symmetry
  int stride_ = 0;      ///< row length of the tables (half_ + 1 rounded up)
  std::vector<T> cos_;  ///< cos(k φ_n), row k−1, k = 1..kMaxOrder
  std::vector<T> sin_;  ///< sin(k φ_n)
};

/// Cumulative density H(φ) = ∫₀^φ h (analytic, double precision).
///
/// 1/D(φ) with z = e^{iφ} is z^m / (q₀² Π(z − w_k) Π(1 − conj(w_k) z)), where w_k are the roots
/// of Σ_k q_k z^{m−k} (all strictly inside the unit disk when B is positive definite). Partial
/// fractions give the poles w_k with residues R_k and 1/conj(w_k) with residues −conj(R_k), so
///
///   H(φ) = q₀/(2π) · Σ_k [ Re(R_k) φ + 2 Im(R_k (log(1 − w_k e^{−iφ}) − log(1 − w_k))) ]
///
/// where both logarithms stay on the principal branch (their arguments have positive real part),
/// which takes care of the winding. H(2π) = q₀ Σ Re R_k = b₀ (residue theorem).
struct MeseCumulative {
  int order = 0;  ///< number of poles used (trailing q_k that vanish lower it)
  PixelStatus status = PixelStatus::bad_parameter;
  double scale = 0;   ///< q₀ / (2π)
  double linear = 0;  ///< Σ Re R_k  (so H(φ) = scale·(linear φ + 2 Σ Im(...)))
  std::array<Complex<double>, kMaxOrder> pole{};         ///< w_k
  std::array<Complex<double>, kMaxOrder> residue{};      ///< R_k
  std::array<Complex<double>, kMaxOrder> log_at_zero{};  ///< log(1 − w_k)
  double uniform_density = 0;  ///< fallback density when status is not ok / biased
};

/// Poles and residues from the moments b[0..m] (double input). Why not from a MeseModel: the mass
/// of the density of a given q is ill-conditioned in q (relative error ≈ ε·b₀/λ_min), so
/// rounding q to double already costs 1e-8 of the mass when λ_min/b₀ ~ 1e-8. Here q comes from an
/// extended-precision (long double) Levinson recursion and the roots are polished in long double,
/// which keeps H(2π) = b₀ to ≈ 1e-11 at λ_min/b₀ ~ 1e-8. Status as mese_prepare; in addition
/// numerical_failure if the roots did not converge or a pole is not inside the unit disk. Every
/// non-ok status falls back to the uniform density b₀/(2π) (bounded, monotone H).
MeseCumulative mese_cumulative_prepare(std::span<const Complex<double>> b) noexcept;

/// H(φ) [mass] for φ ∈ [0, 2π] (other φ are reduced modulo 2π and whole turns add b₀).
double mese_cumulative(const MeseCumulative& cumulative, double phase_rad) noexcept;

/// Total mass H(2π) = b₀ (Theorem 1), from the residues.
double mese_total_mass(const MeseCumulative& cumulative) noexcept;

/// Cumulative transient frame: mass[n] = H(φ_{n+1}) − H(φ_n), φ_n = 2π n / N (the light that
/// arrives in bin n), so Σ mass = b₀. mass.size() = N ≥ 1; returns false otherwise.
bool mese_cumulative_frame(const MeseCumulative& cumulative, std::span<double> mass) noexcept;

}  // namespace tofpipe::core
