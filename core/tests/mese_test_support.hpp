// Test support for the MESE / range / bounds tests: synthetic impulse responses with known moments
// (b_j = ∫ h e^{+ijφ} dφ, seed 000 Eq. 1), adaptive Gauss–Kronrod quadrature, a JSON-lines reader
// for ../shared/vectors/moments.jsonl. Test code only (allocates freely).
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "vectors.hpp"

namespace tofpipe::core::testing {

using Cd = std::complex<double>;
inline constexpr double kTau = 6.283185307179586476925286766559;

/// Sparse returns plus a uniform part: h = Σ w_k δ(φ − φ_k) + uniform_mass / (2π).
struct SparseResponse {
  std::vector<double> phase;
  std::vector<double> weight;
  double uniform_mass = 0;

  std::vector<Cd> moments(int m) const {
    std::vector<Cd> b(m + 1, Cd(0));
    for (std::size_t k = 0; k < phase.size(); ++k)
      for (int j = 0; j <= m; ++j) b[j] += weight[k] * std::polar(1.0, j * phase[k]);
    b[0] += uniform_mass;
    b[0] = Cd(b[0].real(), 0);
    return b;
  }
};

inline SparseResponse random_sparse(std::mt19937_64& rng, int returns, double uniform_fraction) {
  std::uniform_real_distribution<double> phase(0.0, kTau);
  std::uniform_real_distribution<double> weight(0.2, 1.0);
  SparseResponse r;
  double total = 0;
  for (int k = 0; k < returns; ++k) {
    r.phase.push_back(phase(rng));
    r.weight.push_back(weight(rng));
    total += r.weight.back();
  }
  r.uniform_mass = uniform_fraction * total;
  return r;
}

/// Moments of a wrapped Gaussian of mass `mass`, mean mu, std sigma: b_j = mass e^{ijμ − j²σ²/2}.
inline std::vector<Cd> gaussian_moments(int m, double mass, double mu, double sigma) {
  std::vector<Cd> b(m + 1);
  for (int j = 0; j <= m; ++j)
    b[j] = mass * std::exp(-0.5 * j * j * sigma * sigma) * std::polar(1.0, j * mu);
  return b;
}

/// Adaptive Gauss–Kronrod (7/15) on [a, b], split first at the given break points.
inline double integrate(const std::function<double(double)>& f, double a, double b,
                        std::vector<double> breaks, double abs_tol) {
  static const double xk[8] = {
      0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
      0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
      0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
      0.207784955007898467600689403773245, 0.000000000000000000000000000000000};
  static const double wk[8] = {
      0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
      0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
      0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
      0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
  static const double wg[4] = {
      0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
      0.381830050505118944950369775488975, 0.417959183673469387755102040816327};
  struct Piece {
    double a, b;
    int depth;
  };
  breaks.push_back(a);
  breaks.push_back(b);
  std::sort(breaks.begin(), breaks.end());
  std::vector<Piece> stack;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i)
    if (breaks[i] >= a && breaks[i + 1] <= b && breaks[i + 1] > breaks[i])
      stack.push_back({breaks[i], breaks[i + 1], 0});
  const double tol_per_length = abs_tol / (b - a);
  double total = 0;
  while (!stack.empty()) {
    const Piece p = stack.back();
    stack.pop_back();
    const double c = 0.5 * (p.a + p.b), h = 0.5 * (p.b - p.a);
    double kron = wk[7] * f(c), gauss = wg[3] * f(c);
    for (int i = 0; i < 7; ++i) {
      const double s = f(c - h * xk[i]) + f(c + h * xk[i]);
      kron += wk[i] * s;
      if (i % 2 == 1) gauss += wg[i / 2] * s;
    }
    kron *= h;
    gauss *= h;
    // Absolute tolerance spread over the length; or 1e-10 relative / a 1e-11-of-the-range width
    // for pieces under a sharp peak, where rounding of f itself (≈ ε·|q|/|P| ≈ 1e-10 relative at
    // λ_min/b₀ ~ 1e-6) makes |K − G| stall: without these the bisection would never stop.
    const double err = std::abs(kron - gauss);
    if (err <= tol_per_length * (p.b - p.a) || err <= 1e-10 * std::abs(kron) ||
        p.b - p.a < 1e-11 * (b - a) || p.depth > 60) {
      total += kron;
    } else {
      stack.push_back({p.a, c, p.depth + 1});
      stack.push_back({c, p.b, p.depth + 1});
    }
  }
  return total;
}

// ---- moments.jsonl ------------------------------------------------------------------------------

/// One record of ../shared/vectors/moments.jsonl, reduced to what these tests use.
struct VectorRecord {
  std::string kind;
  int m = 0;
  std::vector<Cd> b;
  std::vector<double> mese_phi, mese_density;
  bool positive_definite = false;
  double lambda_min = 0;
};

/// The records of moments.jsonl through the shared JSON-lines reader (vectors.hpp); `about` gets
/// the first line's convention statement, `error` names file and line if the file is unreadable.
inline std::vector<VectorRecord> read_vectors(const std::string& path, std::string& about,
                                              std::string& error) {
  const std::vector<JsonValue> lines = read_json_lines(path, error);
  std::vector<VectorRecord> records;
  if (lines.empty()) return records;
  if (lines.front().has("about")) about = lines.front().at("about").string;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const JsonValue& v = lines[i];
    VectorRecord r;
    r.kind = v.at("kind").string;
    r.m = static_cast<int>(v.at("m").number);
    r.b = v.at("b").complexes();
    if (v.has("mese_phi")) r.mese_phi = v.at("mese_phi").numbers();
    if (v.has("mese_density")) r.mese_density = v.at("mese_density").numbers();
    r.positive_definite = v.at("positive_definite").boolean;
    r.lambda_min = v.at("lambda_min").number;
    records.push_back(std::move(r));
  }
  return records;
}

}  // namespace tofpipe::core::testing
