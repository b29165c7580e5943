// Christoffel function of the moments (christoffel.hpp): one Levinson run on b/b₀, then the
// Szegő recursion of the predictor polynomials' values at w = e^{−iφ}.
#include "tofpipe/core/christoffel.hpp"

#include <algorithm>
#include <cmath>

#include "lane_sincos.hpp"
#include "tofpipe/core/lane_levinson.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::core {

template <class T>
T christoffel_mass(std::span<const Complex<T>> b, T phase_rad) noexcept {
  const int n = static_cast<int>(b.size());
  if (n < 2 || n > kMaxSize || !std::isfinite(phase_rad)) return T(0);
  const T b0 = b[0].real();
  if (!(b0 > T(0)) || !std::isfinite(b0)) return T(0);
  // Unit mass: E_k and the polynomial values are then O(1) for any b₀.
  std::array<Complex<T>, kMaxSize> unit{};
  const T inverse_b0 = T(1) / b0;
  unit[0] = Complex<T>(1);
  for (int j = 1; j < n; ++j) unit[j] = b[j] * inverse_b0;
  const Levinson<T> levinson_run = levinson<T>(std::span<const Complex<T>>(unit.data(), n));
  if (!levinson_run.positive_definite) return T(0);
  const Complex<T> w(std::cos(phase_rad), -std::sin(phase_rad));
  Complex<T> a(1), r(1);
  T sum = T(1);  // |A_0|²/E_0, E_0 = 1
  for (int k = 1; k < n; ++k) {
    const Complex<T> kappa = levinson_run.reflection[k - 1];
    const Complex<T> wr = w * r;
    const Complex<T> next_a = a + kappa * wr;
    r = wr + std::conj(kappa) * a;
    a = next_a;
    sum += std::norm(a) / levinson_run.prediction_error[k];
  }
  const T mass = b0 / sum;  // sum ≥ 1: mass ≤ b₀
  return std::isfinite(mass) ? mass : T(0);
}

template float christoffel_mass<float>(std::span<const Complex<float>>, float) noexcept;
template double christoffel_mass<double>(std::span<const Complex<double>>, double) noexcept;

namespace {

inline constexpr int kLanes = 16;
typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));
typedef int Mask __attribute__((vector_size(kLanes * sizeof(int))));

/// One pass of up to 16 pixels from `start` (count lanes in use; the padding lanes hold
/// b = (1, 0, …, 0), positive definite, and are not stored).
template <int M>
void christoffel_pass(const std::array<std::span<const float>, kMaxSize>& re,
                      const std::array<std::span<const float>, kMaxSize>& im,
                      std::span<const std::span<const float>> phase,
                      std::span<const std::span<const std::uint8_t>> want,
                      std::span<const std::span<float>> mass, std::size_t start,
                      int count) noexcept {
  alignas(64) std::array<float, kLanes> buffer{};
  auto load = [&](std::span<const float> plane, float pad) noexcept {
    Vec v;
    if (count == kLanes) {  // a full pass: one unaligned vector load
      __builtin_memcpy(&v, plane.data() + start, sizeof(v));
      return v;
    }
    std::fill(buffer.begin(), buffer.end(), pad);
    std::copy_n(plane.data() + start, count, buffer.begin());
    __builtin_memcpy(&v, buffer.data(), sizeof(v));
    return v;
  };
  const Vec zero{};
  const Vec one = zero + 1.0f;
  const Vec b0 = load(re[0], 1.0f);
  Mask good = (b0 > 0.0f) & ((b0 - b0) == 0.0f);  // positive and finite
  const Vec inverse_b0 = one / (good ? b0 : one);
  // Levinson on b/b₀ in lanes: lane_levinson on A₀ − x·I with x = −1 is B/b₀ (unit diagonal),
  // the recursion of levinson_shifted (toeplitz.cpp), keeping κ_k and E_k.
  std::array<Vec, M + 1> br{}, bi{};
  for (int k = 1; k <= M; ++k) {
    br[k] = load(re[k], 0.0f) * inverse_b0;
    bi[k] = load(im[k], 0.0f) * inverse_b0;
  }
  LaneLevinsonPass<M, Vec> levinson_run;
  lane_levinson<M, false, Vec, true>(br, bi, -one, levinson_run);
  good &= levinson_run.failed < 0;
  std::array<Vec, M + 1> inverse_error;
  for (int k = 1; k <= M; ++k)
    inverse_error[k] = one / (good ? levinson_run.error[k] : one);  // failed lanes: masked below
  const std::array<Vec, M + 1>& kappa_r = levinson_run.reflection_r;
  const std::array<Vec, M + 1>& kappa_i = levinson_run.reflection_i;
  // μ at each requested phase: the Szegő recursion of A_k(w), R_k(w), w = e^{−iφ}.
  for (std::size_t q = 0; q < phase.size(); ++q) {
    bool any = false;
    for (int l = 0; l < count; ++l) any = any || want[q][start + l] != 0;
    if (!any) {
      std::fill_n(mass[q].data() + start, count, 0.0f);
      continue;
    }
    const Vec theta = load(phase[q], 0.0f);
    Vec cos_t, sin_t;
    detail::lane_sincos(theta, cos_t, sin_t);
    const Vec wr = cos_t, wi = -sin_t;
    Vec a_r = one, a_i = zero, r_r = one, r_i = zero;
    Vec sum = one;
    for (int k = 1; k <= M; ++k) {
      const Vec kr = kappa_r[k], ki = kappa_i[k];
      const Vec wrr = wr * r_r - wi * r_i, wri = wr * r_i + wi * r_r;  // w·R
      const Vec next_ar = a_r + (kr * wrr - ki * wri);                 // A + κ·wR
      const Vec next_ai = a_i + (kr * wri + ki * wrr);
      r_r = wrr + (kr * a_r + ki * a_i);  // wR + conj(κ)·A
      r_i = wri + (kr * a_i - ki * a_r);
      a_r = next_ar;
      a_i = next_ai;
      sum += (a_r * a_r + a_i * a_i) * inverse_error[k];
    }
    const Vec value = b0 / sum;
    const Mask finite = (value - value) == 0.0f;
    const Vec result = (good & finite & (theta - theta == 0.0f)) ? value : zero;
    for (int l = 0; l < count; ++l) mass[q][start + l] = want[q][start + l] != 0 ? result[l] : 0.0f;
  }
}

template <int M>
void christoffel_run(const std::array<std::span<const float>, kMaxSize>& re,
                     const std::array<std::span<const float>, kMaxSize>& im,
                     std::span<const std::span<const float>> phase,
                     std::span<const std::span<const std::uint8_t>> want,
                     std::span<const std::span<float>> mass) noexcept {
  const std::size_t n = re[0].size();
  for (std::size_t start = 0; start < n; start += kLanes) {
    const int count = static_cast<int>(std::min<std::size_t>(kLanes, n - start));
    christoffel_pass<M>(re, im, phase, want, mass, start, count);
  }
}

}  // namespace

bool christoffel_mass_batch(int m, const std::array<std::span<const float>, kMaxSize>& re,
                            const std::array<std::span<const float>, kMaxSize>& im,
                            std::span<const std::span<const float>> phase,
                            std::span<const std::span<const std::uint8_t>> want,
                            std::span<const std::span<float>> mass) noexcept {
  if (m < 1 || m > kMaxOrder) return false;
  const std::size_t n = re[0].size();
  for (int j = 1; j <= m; ++j)
    if (re[j].size() != n || im[j].size() != n) return false;
  if (phase.size() != want.size() || phase.size() != mass.size()) return false;
  for (std::size_t q = 0; q < phase.size(); ++q)
    if (phase[q].size() != n || want[q].size() != n || mass[q].size() != n) return false;
  switch (m) {
    case 1:
      christoffel_run<1>(re, im, phase, want, mass);
      break;
    case 2:
      christoffel_run<2>(re, im, phase, want, mass);
      break;
    case 3:
      christoffel_run<3>(re, im, phase, want, mass);
      break;
    case 4:
      christoffel_run<4>(re, im, phase, want, mass);
      break;
    case 5:
      christoffel_run<5>(re, im, phase, want, mass);
      break;
    case 6:
      christoffel_run<6>(re, im, phase, want, mass);
      break;
    case 7:
      christoffel_run<7>(re, im, phase, want, mass);
      break;
    case 8:
      christoffel_run<8>(re, im, phase, want, mass);
      break;
  }
  return true;
}

}  // namespace tofpipe::core
