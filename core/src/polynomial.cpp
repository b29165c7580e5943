// Complex polynomial roots, degree ≤ 2·kMaxOrder: Aberth–Ehrlich simultaneous iteration with a
// backward-error stopping rule and Newton polishing (Bini 1996, "Numerical computation of
// polynomial zeros by means of Aberth's method"). Allocation-free, noexcept.
#include "tofpipe/core/polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tofpipe::core {
namespace {

/// a / b without the library's inf/NaN-recovering slow path (b ≠ 0 is checked by the callers).
template <class T>
Complex<T> divide(Complex<T> a, Complex<T> b) noexcept {
  const T inv = T(1) / std::norm(b);
  return Complex<T>((a.real() * b.real() + a.imag() * b.imag()) * inv,
                    (a.imag() * b.real() - a.real() * b.imag()) * inv);
}

/// p(z) and p'(z) by Horner, plus the running bound Σ|c_k||z|^k used for the backward error
/// (`magnitudes` holds |c_k|, computed once per call).
template <class T>
struct Evaluation {
  Complex<T> value;
  Complex<T> derivative;
  T magnitude_bound;
};

template <class T>
Evaluation<T> evaluate(const Complex<T>* c, const T* magnitudes, int degree,
                       Complex<T> z) noexcept {
  Complex<T> p = c[degree];
  Complex<T> dp(0);
  const T az = std::sqrt(std::norm(z));
  T bound = magnitudes[degree];
  for (int k = degree - 1; k >= 0; --k) {
    dp = dp * z + p;
    p = p * z + c[k];
    bound = bound * az + magnitudes[k];
  }
  return {p, dp, bound};
}

}  // namespace

template <class T>
Complex<T> polynomial_eval(std::span<const Complex<T>> coeffs, Complex<T> z) noexcept {
  if (coeffs.empty()) return Complex<T>(0);
  Complex<T> p = coeffs.back();
  for (std::size_t k = coeffs.size() - 1; k-- > 0;) p = p * z + coeffs[k];
  return p;
}

template <class T>
int polynomial_roots(std::span<const Complex<T>> coeffs,
                     std::span<Complex<T>, kMaxPolynomialDegree> roots) noexcept {
  for (auto& r : roots) r = Complex<T>(0);
  int degree = static_cast<int>(coeffs.size()) - 1;
  for (const auto& c : coeffs) {
    if (!std::isfinite(c.real()) || !std::isfinite(c.imag())) return -1;
  }
  // Deflate exact zero leading coefficients (the degree drops) …
  while (degree >= 0 && coeffs[degree] == Complex<T>(0)) --degree;
  if (degree <= 0) return 0;  // constant (or zero) polynomial: no roots to report
  if (degree > kMaxPolynomialDegree) return -1;
  // … and exact zero trailing coefficients (roots at the origin, exact).
  int zeros_at_origin = 0;
  while (coeffs[zeros_at_origin] == Complex<T>(0)) ++zeros_at_origin;
  const int n = degree - zeros_at_origin;  // degree of the reduced polynomial
  std::array<Complex<T>, kMaxPolynomialDegree + 1> c{};
  for (int k = 0; k <= n; ++k) c[k] = coeffs[k + zeros_at_origin];
  // Normalise to a monic polynomial: scale-free stopping rule.
  const Complex<T> lead = c[n];
  for (int k = 0; k <= n; ++k) c[k] = divide(c[k], lead);
  std::array<T, kMaxPolynomialDegree + 1> magnitudes{};
  for (int k = 0; k <= n; ++k) magnitudes[k] = std::sqrt(std::norm(c[k]));

  Complex<T>* z = roots.data();
  if (n == 1) {
    z[0] = -c[0];
  } else if (n > 1) {
    // Start on a circle of radius |c0|^{1/n} (geometric mean of the root moduli), rotated off
    // the real axis so that conjugate-symmetric inputs do not start on a symmetry line.
    const T radius = std::max(std::pow(std::abs(c[0]), T(1) / T(n)), std::numeric_limits<T>::min());
    constexpr T kTwoPiT = T(kTwoPi);
    for (int i = 0; i < n; ++i) {
      const T angle = kTwoPiT * (T(i) + T(0.25)) / T(n) + T(0.4);
      z[i] = std::polar(radius, angle);
    }
    constexpr T eps = std::numeric_limits<T>::epsilon();
    constexpr int kMaxIterations = 200;
    std::array<bool, kMaxPolynomialDegree> done{};
    int remaining = n;
    for (int it = 0; it < kMaxIterations && remaining > 0; ++it) {
      for (int i = 0; i < n; ++i) {
        if (done[i]) continue;
        const Evaluation<T> e = evaluate(c.data(), magnitudes.data(), n, z[i]);
        // Backward-error stop: |p(z)| within the rounding of Horner's rule ⇒ z is an exact root
        // of a polynomial whose coefficients differ from ours by O(eps) relative. This also
        // stops clustered/multiple roots, which Aberth only approaches linearly.
        const T backward = T(4) * T(n) * eps * e.magnitude_bound;
        if (std::norm(e.value) <= backward * backward) {
          done[i] = true;
          --remaining;
          continue;
        }
        Complex<T> repulsion(0);
        for (int j = 0; j < n; ++j) {
          if (j != i) {
            const Complex<T> d = z[i] - z[j];
            if (d != Complex<T>(0)) repulsion += std::conj(d) / std::norm(d);
          }
        }
        Complex<T> step;
        if (e.derivative == Complex<T>(0)) {
          step = Complex<T>(eps * (T(1) + std::abs(z[i])), 0);  // kick off a stationary point
        } else {
          const Complex<T> newton = divide(e.value, e.derivative);
          const Complex<T> denominator = Complex<T>(1) - newton * repulsion;
          step = denominator == Complex<T>(0) ? newton : divide(newton, denominator);
        }
        z[i] -= step;
        if (!std::isfinite(z[i].real()) || !std::isfinite(z[i].imag())) {
          z[i] = std::polar(T(1), T(i));
        }
        if (std::norm(step) <= eps * eps * std::norm(z[i])) {
          done[i] = true;
          --remaining;
        }
      }
    }
    // Newton polishing on the original (monic) polynomial: keep a step only if it lowers |p|.
    for (int i = 0; i < n; ++i) {
      for (int pass = 0; pass < 2; ++pass) {
        const Evaluation<T> e = evaluate(c.data(), magnitudes.data(), n, z[i]);
        if (e.derivative == Complex<T>(0)) break;
        const Complex<T> candidate = z[i] - divide(e.value, e.derivative);
        if (!(std::norm(evaluate(c.data(), magnitudes.data(), n, candidate).value) <
              std::norm(e.value))) {
          break;
        }
        z[i] = candidate;
      }
    }
    if (remaining > 0) {
      // Accept roots whose backward error is within a looser bound (clusters in float).
      for (int i = 0; i < n; ++i) {
        if (done[i]) continue;
        const Evaluation<T> e = evaluate(c.data(), magnitudes.data(), n, z[i]);
        const T loose = T(64) * T(n) * eps * e.magnitude_bound;
        if (std::norm(e.value) > loose * loose) {
          for (int k = 0; k < zeros_at_origin; ++k) z[n + k] = Complex<T>(0);
          return -1;
        }
      }
    }
  }
  for (int k = 0; k < zeros_at_origin; ++k) z[n + k] = Complex<T>(0);
  return degree;
}

#define TOFPIPE_INSTANTIATE_POLYNOMIAL(T)                                                 \
  template int polynomial_roots<T>(std::span<const Complex<T>>,                           \
                                   std::span<Complex<T>, kMaxPolynomialDegree>) noexcept; \
  template Complex<T> polynomial_eval<T>(std::span<const Complex<T>>, Complex<T>) noexcept;

TOFPIPE_INSTANTIATE_POLYNOMIAL(float)
TOFPIPE_INSTANTIATE_POLYNOMIAL(double)

#undef TOFPIPE_INSTANTIATE_POLYNOMIAL

}  // namespace tofpipe::core
