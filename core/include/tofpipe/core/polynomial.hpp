// Small complex polynomial solvers (no Eigen): roots of degree ≤ 2·kMaxOrder.
#pragma once

#include <array>
#include <span>

#include "tofpipe/core/conventions.hpp"

namespace tofpipe::core {

inline constexpr int kMaxPolynomialDegree = 2 * kMaxOrder;

/// Roots of p(z) = Σ_k coeffs[k] z^k (coeffs.size() − 1 = degree ≤ kMaxPolynomialDegree).
/// Aberth–Ehrlich (or equivalent) with polishing; returns the number of roots written
/// (= degree after trimming zero leading coefficients), or −1 if it did not converge.
template <class T>
int polynomial_roots(std::span<const Complex<T>> coeffs,
                     std::span<Complex<T>, kMaxPolynomialDegree> roots) noexcept;

/// Evaluate p(z) (Horner).
template <class T>
Complex<T> polynomial_eval(std::span<const Complex<T>> coeffs, Complex<T> z) noexcept;

}  // namespace tofpipe::core
