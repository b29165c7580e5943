// Brute-force dense references for the Toeplitz tests (double only, test code): the full
// Hermitian Toeplitz matrix B_jk = b_{j−k}, a cyclic Jacobi eigen solver and a dense complex
// Gaussian elimination. O(n³) and deliberately unrelated to the O(m²) algorithms under test.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <span>
#include <vector>

namespace tofpipe::core::testing {

using cd = std::complex<double>;

/// B_jk = b_{j−k} with b_{−j} = conj(b_j) (conventions.hpp).
inline std::vector<std::vector<cd>> dense_toeplitz(std::span<const cd> b) {
  const int n = static_cast<int>(b.size());
  std::vector<std::vector<cd>> m(n, std::vector<cd>(n));
  for (int j = 0; j < n; ++j)
    for (int k = 0; k < n; ++k) m[j][k] = j >= k ? b[j - k] : std::conj(b[k - j]);
  for (int j = 0; j < n; ++j) m[j][j] = cd(b[0].real(), 0);
  return m;
}

struct DenseEigen {
  std::vector<double> values;            // ascending
  std::vector<std::vector<cd>> vectors;  // vectors[i] belongs to values[i], unit norm
};

/// Eigen decomposition of a Hermitian n×n matrix through the real symmetric 2n×2n embedding
/// [[Re, −Im], [Im, Re]] (each eigenvalue appears twice) and cyclic Jacobi rotations.
inline DenseEigen hermitian_eigen(const std::vector<std::vector<cd>>& h) {
  const int n = static_cast<int>(h.size());
  const int N = 2 * n;
  std::vector<std::vector<double>> a(N, std::vector<double>(N)), v(N, std::vector<double>(N));
  for (int j = 0; j < n; ++j)
    for (int k = 0; k < n; ++k) {
      a[j][k] = h[j][k].real();
      a[j + n][k + n] = h[j][k].real();
      a[j + n][k] = h[j][k].imag();
      a[j][k + n] = -h[j][k].imag();
    }
  for (int i = 0; i < N; ++i) v[i][i] = 1;
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0;
    for (int p = 0; p < N; ++p)
      for (int q = p + 1; q < N; ++q) off += a[p][q] * a[p][q];
    if (off < 1e-300) break;
    for (int p = 0; p < N; ++p)
      for (int q = p + 1; q < N; ++q) {
        if (std::abs(a[p][q]) < 1e-300) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < N; ++k) {
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < N; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < N; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  std::vector<int> order(N);
  for (int i = 0; i < N; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int x, int y) { return a[x][x] < a[y][y]; });
  DenseEigen out;
  for (int i = 0; i < N; i += 2) {  // eigenvalues come in pairs; take one of each pair
    const int col = order[i];
    out.values.push_back(a[col][col]);
    std::vector<cd> vec(n);
    double norm = 0;
    for (int j = 0; j < n; ++j) {
      vec[j] = cd(v[j][col], v[j + n][col]);
      norm += std::norm(vec[j]);
    }
    for (auto& x : vec) x /= std::sqrt(norm);
    out.vectors.push_back(vec);
  }
  return out;
}

/// Solve M x = r by Gaussian elimination with partial pivoting.
inline std::vector<cd> dense_solve(std::vector<std::vector<cd>> m, std::vector<cd> r) {
  const int n = static_cast<int>(m.size());
  for (int c = 0; c < n; ++c) {
    int piv = c;
    for (int i = c + 1; i < n; ++i)
      if (std::abs(m[i][c]) > std::abs(m[piv][c])) piv = i;
    std::swap(m[c], m[piv]);
    std::swap(r[c], r[piv]);
    for (int i = c + 1; i < n; ++i) {
      const cd f = m[i][c] / m[c][c];
      for (int k = c; k < n; ++k) m[i][k] -= f * m[c][k];
      r[i] -= f * r[c];
    }
  }
  std::vector<cd> x(n);
  for (int i = n - 1; i >= 0; --i) {
    cd s = r[i];
    for (int k = i + 1; k < n; ++k) s -= m[i][k] * x[k];
    x[i] = s / m[i][i];
  }
  return x;
}

/// ‖(M − λ I) c‖₂.
inline double eigen_residual(const std::vector<std::vector<cd>>& m, double lambda,
                             std::span<const cd> c) {
  double r2 = 0;
  const int n = static_cast<int>(m.size());
  for (int j = 0; j < n; ++j) {
    cd s = -lambda * c[j];
    for (int k = 0; k < n; ++k) s += m[j][k] * c[k];
    r2 += std::norm(s);
  }
  return std::sqrt(r2);
}

/// Moments of Σ w_k δ(φ − φ_k) + u/(2π): b_j = Σ w_k e^{i j φ_k} + u δ_{j0} (seed 000, Eq. 1, 4).
inline std::vector<cd> sparse_moments(int m, std::span<const double> phases,
                                      std::span<const double> weights, double uniform = 0) {
  std::vector<cd> b(m + 1);
  for (int j = 0; j <= m; ++j)
    for (std::size_t k = 0; k < phases.size(); ++k)
      b[j] += weights[k] * std::polar(1.0, j * phases[k]);
  b[0] = cd(b[0].real() + uniform, 0);
  return b;
}

/// Adversarial moments for "never NaN, never a crash" tests: magnitudes from 1e-30 to 1e30
/// (1e±18 in float), some zero, some 1e3 × the rest, not necessarily valid.
template <class T>
std::vector<std::complex<T>> garbage(std::mt19937& rng, int m) {
  std::uniform_real_distribution<double> expo(sizeof(T) >= 8 ? -30.0 : -18.0,
                                              sizeof(T) >= 8 ? 30.0 : 18.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 5);
  const double level = std::pow(10.0, expo(rng));
  std::vector<std::complex<T>> b(m + 1);
  for (int j = 0; j <= m; ++j) {
    const int kind = pick(rng);
    const double mag = kind == 0 ? 0.0 : kind == 1 ? level * 1e3 : level;
    b[j] = std::complex<T>(T(mag * unit(rng)), j == 0 ? T(0) : T(mag * unit(rng)));
  }
  return b;
}

}  // namespace tofpipe::core::testing
