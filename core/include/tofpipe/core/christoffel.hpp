// The Christoffel function of the moments: the largest mass a single return at phase φ can carry
// in any non-negative h with moments b_0..b_m,
//
//   μ(φ) = 1 / (s(φ)* B⁻¹ s(φ)),   s_j(φ) = e^{ijφ},  B_jk = b_{j−k}   (B positive definite),
//
// (Grenander & Szegő 1958, Ch. 2; the r → 1 limit of the Karlsson–Georgiou bounds of seed 000
// Sec. 5.2, error_bounds.hpp). Why it bounds the mass: if h = w·δ_φ + g with g ≥ 0, then
// B − w s s* ⪰ 0, so w ≤ 1/(s* B⁻¹ s); and the bound is attained by the canonical representation
// with a node at φ. Known answer: one Dirac of weight w at φ₀ plus a uniform part of mass u
// (b₀ = w + u, B = w s s* + u I) gives μ(φ₀) = w + u/(m + 1) (Sherman–Morrison).
//
// BatchSolver reports it as the direct component of a MESE (diffuse) pixel: the MESE is a
// density, not a sum of returns, and μ at its first peak is the light the moments allow in a
// return at that range — the direct return plus whatever of the indirect light falls within the
// resolution 2π/(m + 1) of it (the uniform share u/(m + 1) above). indirect = b₀ − direct.
//
// Evaluation: from one Levinson run on b/b₀ (unit mass, so float holds for any b₀), B⁻¹ =
// X diag(1/E_k) X* with the backward predictors X (toeplitz.hpp), so s*B⁻¹s = Σ_k |A_k(w)|²/E_k,
// A_k the order-k predictor polynomial at w = e^{−iφ}; its values follow the Szegő recursion
//   A_k = A_{k−1} + κ_k w R_{k−1},  R_k = w R_{k−1} + conj(κ_k) A_{k−1},  A_0 = R_0 = 1
// (R_k = w^k conj(A_k) on the unit circle), O(m) per phase after the O(m²) Levinson run.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "tofpipe/core/conventions.hpp"

namespace tofpipe::core {

/// μ(φ) [units of b]; 0 when B is not positive definite (no non-negative h has these moments, or
/// it is a sum of ≤ m Diracs: bias first), when b₀ ≤ 0 or anything is not finite, or b.size() − 1
/// is outside 1..kMaxOrder. noexcept, allocation-free; float and double.
template <class T>
T christoffel_mass(std::span<const Complex<T>> b, T phase_rad) noexcept;

/// christoffel_mass<float> for many pixels (structure of arrays, one pixel per SIMD lane, 16 per
/// pass): pixel p has b_j = (re[j][p], im[j][p]) (im[0] ignored), and for every plane q,
/// mass[q][p] = μ_p(phase[q][p]) where want[q][p] ≠ 0, else 0. The same operations as the scalar
/// function in vector form (cos/sin by a vector polynomial): results agree within float rounding
/// (christoffel_test states the tolerance). Returns false, writing nothing, when m is outside
/// 1..kMaxOrder or the spans are inconsistent (want, phase, mass: one plane each, same length as
/// re[0]). noexcept, allocation-free.
bool christoffel_mass_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                            const std::array<std::span<const float>, kMaxSize>& im,
                            std::span<const std::span<const float>> phase,
                            std::span<const std::span<const std::uint8_t>> want,
                            std::span<const std::span<float>> mass) noexcept;

}  // namespace tofpipe::core
