// MESE range: first local maximum of h above a relative threshold (seed 000, Sec. 5.3).
#include "tofpipe/core/mese_range.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "tofpipe/core/polynomial.hpp"

namespace tofpipe::core {

/// Grid phases per harmonic for the FAST search (see mese_range_test for the disagreement rate).
inline constexpr int kFastGridPerOrder = 16;

namespace {

/// D, D', D'' at the phase whose unit vector is (cos φ, sin φ) = (ur, ui). e^{ilφ} by repeated
/// multiplication, written out in reals (std::complex's operator* guards NaN/inf through a
/// library call, too slow for the hot path).
template <class T>
void derivatives_at_unit(const MeseModel<T>& model, T ur, T ui, T& d, T& d1, T& d2) noexcept {
  T er = ur;
  T ei = ui;
  d = model.cos_coeff[0];
  d1 = 0;
  d2 = 0;
  for (int l = 1; l <= model.m; ++l) {
    const T c = model.cos_coeff[l] * er + model.sin_coeff[l] * ei;
    const T s = model.sin_coeff[l] * er - model.cos_coeff[l] * ei;
    d += c;
    d1 += T(l) * s;
    d2 -= T(l * l) * c;
    const T nr = er * ur - ei * ui;
    ei = er * ui + ei * ur;
    er = nr;
  }
}

/// h at the phase with unit vector (ur, ui): scale / |Σ p_k e^{−ikφ}|² (Horner, accurate near the
/// near-zeros of D̃ that make sharp peaks). Everything but `scale` is normalised (mese.hpp), so
/// only the final quotient carries the magnitude of b; it is clamped to the range of T.
template <class T>
T density_at_unit(const MeseModel<T>& model, T ur, T ui) noexcept {
  const T wr = ur;
  const T wi = -ui;
  T pr = model.p[model.m].real();
  T pi = model.p[model.m].imag();
  for (int k = model.m - 1; k >= 0; --k) {
    const T nr = pr * wr - pi * wi + model.p[k].real();
    pi = pr * wi + pi * wr + model.p[k].imag();
    pr = nr;
  }
  const T floor =
      model.cos_coeff[0] * std::numeric_limits<T>::epsilon() * std::numeric_limits<T>::epsilon();
  return std::min(model.scale / std::max(pr * pr + pi * pi, floor), std::numeric_limits<T>::max());
}

/// (cos, sin) of centre + δ from (cos, sin) of the grid centre, |δ| ≤ 0.4: Taylor to δ⁷ (error
/// < 2e-8 · |δ/0.2|⁸), so no libm call in the FAST refinement.
template <class T>
void unit_near(T base_r, T base_i, T delta, T& ur, T& ui) noexcept {
  const T q = delta * delta;
  const T c =
      T(1) - q * (T(0.5) - q * (T(1) / T(24) - q * (T(1) / T(720) - q * (T(1) / T(40320)))));
  const T s = delta * (T(1) - q * (T(1) / T(6) - q * (T(1) / T(120) - q * (T(1) / T(5040)))));
  ur = base_r * c - base_i * s;
  ui = base_r * s + base_i * c;
}

}  // namespace

template <class T>
void mese_denominator_derivatives(const MeseModel<T>& model, T phase_rad, T& d, T& d1,
                                  T& d2) noexcept {
  derivatives_at_unit(model, static_cast<T>(std::cos(phase_rad)),
                      static_cast<T>(std::sin(phase_rad)), d, d1, d2);
}

int mese_critical_polynomial(const MeseModel<double>& model,
                             std::span<Complex<double>, 2 * kMaxOrder + 1> coeffs) noexcept {
  const int m = model.m;
  for (auto& c : coeffs) c = 0;
  for (int j = 0; j <= m; ++j)
    for (int k = 0; k <= m; ++k)
      coeffs[m + j - k] += std::conj(model.p[j]) * model.p[k] * static_cast<double>(j - k);
  return 2 * m;
}

namespace {

template <class T>
T wrap_phase(T phi) noexcept {
  const T two_pi = static_cast<T>(kTwoPi);
  // FAST phases are a grid phase ± one cell: at most one turn off, no libm call needed.
  if (phi < 0 && phi >= -two_pi) phi += two_pi;
  if (phi >= two_pi && phi < 2 * two_pi) phi -= two_pi;
  if (!(phi >= 0 && phi < two_pi)) phi = std::fmod(phi, two_pi);
  if (phi < 0) phi += two_pi;
  if (phi >= two_pi) phi = 0;
  return phi;
}

/// Newton on D'(φ) = 0 from `phi`, steps limited to `max_step` [rad]. Returns false if it ends at
/// a point that is not a minimum of D (D'' ≤ 0).
template <class T>
bool refine_minimum(const MeseModel<T>& model, T& phi, T max_step, int iterations) noexcept {
  T d, d1, d2;
  for (int it = 0; it < iterations; ++it) {
    mese_denominator_derivatives(model, phi, d, d1, d2);
    if (!(d2 > 0)) return false;
    const T delta = std::clamp(d1 / d2, -max_step, max_step);
    phi -= delta;
    if (std::abs(delta) <= T(4) * std::numeric_limits<T>::epsilon()) break;
  }
  mese_denominator_derivatives(model, phi, d, d1, d2);
  return d2 > 0;
}

/// A local minimum of D inside (lo, hi), known to exist because D' < 0 at lo and D' > 0 at hi
/// (or D sampled at the ends exceeds D in between). Safeguarded Newton: a Newton step on D' that
/// stays inside the bracket, else bisection by the sign of D' (D' < 0 left of a minimum). Phases
/// are offsets from a grid centre whose unit vector is (base_r, base_i); |offsets| ≤ 0.4 rad.
/// Returns the offset of the minimum and h there.
template <class T>
T bracketed_minimum(const MeseModel<T>& model, T base_r, T base_i, T delta, T lo, T hi,
                    int iterations, T& density) noexcept {
  T d, d1, d2, ur, ui;
  for (int it = 0; it < iterations; ++it) {
    unit_near(base_r, base_i, delta, ur, ui);
    derivatives_at_unit(model, ur, ui, d, d1, d2);
    if (d1 > 0)
      hi = delta;
    else
      lo = delta;
    if (d2 > 0) {
      const T step = d1 / d2;
      const T next = delta - step;
      // Newton is quadratic: once the step is this small the next one is below rounding.
      if (std::abs(step) <= T(64) * std::numeric_limits<T>::epsilon()) {
        delta = next;
        break;
      }
      if (next >= lo && next <= hi) {
        delta = next;
        continue;
      }
    }
    const T next = T(0.5) * (lo + hi);
    if (next == delta) break;
    delta = next;
  }
  unit_near(base_r, base_i, delta, ur, ui);
  density = density_at_unit(model, ur, ui);
  return delta;
}

/// Refinement of the sampled minima in SIMD lanes: lane i holds one minimum (offset delta from its
/// grid centre, unit vector of the centre, bracket [lo, hi]) together with the coefficients q of
/// its own pixel, so one pixel's minima (mese_range_fast) or those of several consecutive pixels
/// (mese_range_fast_batch) run through one latency chain, and the loops over lanes are SIMD
/// instructions. Safeguarded Newton as in bracketed_minimum, written without branches: at least
/// kLaneIterations steps, then more (up to kLaneMaxIterations) while some lane's last step was not
/// a small Newton step; lanes still unconverged then are finished by bracketed_minimum.
inline constexpr int kPixelLanes = kMaxOrder;      ///< one pixel: at most m ≤ 8 minima
inline constexpr int kBatchLanes = 2 * kMaxOrder;  ///< several pixels
inline constexpr int kLaneIterations = 2;
inline constexpr int kLaneMaxIterations = 4;

/// A Newton step this small leaves an error of order step² · |D‴/D″| below float rounding of
/// the phase (D‴/D″ ≲ 1/width of the sharpest peak the biasing allows).
template <class T>
inline constexpr T kConvergedStep = sizeof(T) >= 8 ? T(1e-9) : T(2e-5);

template <class T, int W>
struct MinimumLanes {
  static constexpr int kLanes = W;
  // clear() first: idle lanes then hold zeros (P ≡ 0: bisection only, density 0) or, after a
  // flush, stale finite data of earlier pixels; both are harmless.
  int count = 0;  ///< lanes in use
  alignas(64) std::array<T, kLanes> base_r;
  alignas(64) std::array<T, kLanes> base_i;
  alignas(64) std::array<T, kLanes> delta;
  alignas(64) std::array<T, kLanes> lo;
  alignas(64) std::array<T, kLanes> hi;
  alignas(64) std::array<T, kLanes> last_step;  ///< |Newton step| of the last iteration, or ∞
  alignas(64) std::array<T, kLanes> density;
  alignas(64) std::array<T, kLanes> scale;  ///< the lane's pixel's q₀/2π
  alignas(64) std::array<T, kLanes> floor;  ///< its D floor (as density_at_unit)
  alignas(64) std::array<std::array<T, kLanes>, kMaxSize> q_re;  ///< its p_k, k = 0..M
  alignas(64) std::array<std::array<T, kLanes>, kMaxSize> q_im;

  /// Adds a minimum of `model` at grid unit vector (r, i) + offset start in the bracket [lo, hi].
  /// Zeros in every lane; with kShared (one pixel, coefficients broadcast) only the per-lane
  /// search state is touched.
  template <bool kShared>
  void clear() noexcept {
    count = 0;
    base_r.fill(0);
    base_i.fill(0);
    delta.fill(0);
    lo.fill(0);
    hi.fill(0);
    if constexpr (kShared) return;
    scale.fill(0);
    floor.fill(0);
    for (auto& row : q_re) row.fill(0);
    for (auto& row : q_im) row.fill(0);
  }

  /// kShared: all lanes belong to one pixel (refine_lanes broadcasts its coefficients).
  template <int M, bool kShared>
  int add(const MeseModel<T>& model, T r, T i, T start, T bracket_lo, T bracket_hi) noexcept {
    const int lane = count++;
    base_r[lane] = r;
    base_i[lane] = i;
    delta[lane] = start;
    lo[lane] = bracket_lo;
    hi[lane] = bracket_hi;
    if constexpr (kShared) return lane;
    scale[lane] = model.scale;
    floor[lane] =
        model.cos_coeff[0] * std::numeric_limits<T>::epsilon() * std::numeric_limits<T>::epsilon();
    for (int k = 0; k <= M; ++k) {
      q_re[k][lane] = model.p[k].real();
      q_im[k][lane] = model.p[k].imag();
    }
    return lane;
  }
};

/// The lanes as GCC vectors (left to the auto-vectorizer, the unrolled lane loops stayed scalar).
template <class T, int W>
struct LaneVector {
  typedef T type __attribute__((vector_size(W * sizeof(T))));
};

/// kShared: every lane belongs to `model` (one pixel), so its coefficients are broadcast instead of
/// read per lane.
template <int M, bool kShared, class T, int W>
void refine_lanes(MinimumLanes<T, W>& lanes, const MeseModel<T>& model) noexcept {
  constexpr int kLanes = W;
  using V = typename LaneVector<T, W>::type;
  static_assert(sizeof(V) == kLanes * sizeof(T));
  auto load = [](const std::array<T, kLanes>& a) noexcept {
    V v;
    std::memcpy(&v, a.data(), sizeof(V));
    return v;
  };
  const V base_r = load(lanes.base_r);
  const V base_i = load(lanes.base_i);
  V delta = load(lanes.delta);
  V lo = load(lanes.lo);
  V hi = load(lanes.hi);
  std::array<V, M + 1> qr, qi;
  const V zero = delta * T(0);
  for (int k = 0; k <= M; ++k) {
    if constexpr (kShared) {
      qr[k] = zero + model.p[k].real();
      qi[k] = zero + model.p[k].imag();
    } else {
      qr[k] = load(lanes.q_re[k]);
      qi[k] = load(lanes.q_im[k]);
    }
  }
  V last_step = zero + std::numeric_limits<T>::infinity();
  // D, D', D'' and h from one complex Horner pass per iteration: with w = e^{−iφ},
  // P = Σ p_k w^k, P1 = Σ k p_k w^k, P2 = Σ k² p_k w^k (D is the normalised D̃ of mese.hpp) (dP/dφ =
  // −i P1, d²P/dφ² = −P2),
  //   D = |P|²,  D' = 2 Im(conj(P) P1),  D'' = 2 (|P1|² − Re(conj(P) P2)).
  // The product form keeps D and D' accurate near the near-zeros of D (sharp peaks), and h at the
  // minimum comes from the same pass: D_min ≈ D − D'²/(2D'') = D − step·D'/2 after the Newton
  // step (second order in the step; converged lanes have steps ≤ kConvergedStep).
  V minimum = zero + T(1);
  for (int it = 0; it < kLaneMaxIterations; ++it) {
    // e^{−iφ} for φ = centre + δ (unit_near's Taylor series, |δ| ≤ 0.4).
    const V q2 = delta * delta;
    const V c =
        T(1) - q2 * (T(0.5) - q2 * (T(1) / T(24) - q2 * (T(1) / T(720) - q2 * (T(1) / T(40320)))));
    const V s = delta * (T(1) - q2 * (T(1) / T(6) - q2 * (T(1) / T(120) - q2 * (T(1) / T(5040)))));
    const V wr = base_r * c - base_i * s;
    const V wi = -(base_r * s + base_i * c);
    V pr = qr[M], pi = qi[M];
    V p1r = T(M) * qr[M], p1i = T(M) * qi[M];
    V p2r = T(M * M) * qr[M], p2i = T(M * M) * qi[M];
    for (int k = M - 1; k >= 0; --k) {
      const V nr = pr * wr - pi * wi + qr[k];
      pi = pr * wi + pi * wr + qi[k];
      pr = nr;
      const V n1 = p1r * wr - p1i * wi + T(k) * qr[k];
      p1i = p1r * wi + p1i * wr + T(k) * qi[k];
      p1r = n1;
      const V n2 = p2r * wr - p2i * wi + T(k * k) * qr[k];
      p2i = p2r * wi + p2i * wr + T(k * k) * qi[k];
      p2r = n2;
    }
    const V d = pr * pr + pi * pi;
    const V d1 = T(2) * (pr * p1i - pi * p1r);
    const V d2 = T(2) * (p1r * p1r + p1i * p1i - (pr * p2r + pi * p2i));
    const auto rising = d1 > T(0);  // D' > 0: the minimum is left of δ
    lo = rising ? lo : delta;
    hi = rising ? delta : hi;
    // d2 > 0 keeps a maximum of D from attracting Newton; the division is guarded so that no lane
    // produces inf/NaN.
    const auto convex = d2 > T(0);
    const V step = convex ? d1 / (convex ? d2 : zero + T(1)) : zero;
    const V next = delta - step;
    const V magnitude = step < T(0) ? -step : step;
    // A step at rounding level is taken even if it leaves the bracket: once δ has converged the
    // bracket has collapsed onto it and the sign of D' is noise (bracketed_minimum stops there).
    const auto newton = convex & (((next >= lo) & (next <= hi)) | (magnitude <= kConvergedStep<T>));
    delta = newton ? next : T(0.5) * (lo + hi);
    last_step = newton ? magnitude : zero + std::numeric_limits<T>::infinity();
    const V predicted = d - T(0.5) * step * d1;
    minimum = newton ? (predicted > T(0.5) * d ? predicted : T(0.5) * d) : d;
    if (it + 1 >= kLaneIterations) {
      bool converged = true;
      for (int i = 0; i < lanes.count; ++i) converged &= last_step[i] <= kConvergedStep<T>;
      if (converged) break;
    }
  }
  V floor, scale;
  if constexpr (kShared) {
    floor = zero + model.cos_coeff[0] * std::numeric_limits<T>::epsilon() *
                       std::numeric_limits<T>::epsilon();
    scale = zero + model.scale;
  } else {
    floor = load(lanes.floor);
    scale = load(lanes.scale);
  }
  const V denominator = minimum > floor ? minimum : floor;
  V density = denominator > T(0) ? scale / denominator : zero;  // idle lanes: 0
  // Only `scale` carries the magnitude of b (mese.hpp): clamp to the range of T, as
  // density_at_unit.
  density =
      density < std::numeric_limits<T>::max() ? density : zero + std::numeric_limits<T>::max();
  std::memcpy(lanes.delta.data(), &delta, sizeof(V));
  std::memcpy(lanes.lo.data(), &lo, sizeof(V));
  std::memcpy(lanes.hi.data(), &hi, sizeof(V));
  std::memcpy(lanes.last_step.data(), &last_step, sizeof(V));
  std::memcpy(lanes.density.data(), &density, sizeof(V));
}

template <class T>
bool validate(const MeseModel<T>& model, const MeseRangeOptions& options,
              MeseRange<T>& result) noexcept {
  if (!(options.relative_threshold > 0 && options.relative_threshold <= 1)) {
    result.status = PixelStatus::bad_parameter;
    return false;
  }
  if (model.status != PixelStatus::ok && model.status != PixelStatus::biased) {
    result.status = model.status;
    return false;
  }
  if (model.m < 1) {  // constant density: no peak
    result.status = PixelStatus::no_return;
    return false;
  }
  return true;
}

/// Sort the peaks (phase, density), drop duplicates, pick the first above the threshold.
template <class T>
void choose(const MeseModel<T>& model, const MeseRangeOptions& options, int count,
            std::array<T, 3 * kMaxOrder>& phases, std::array<T, 3 * kMaxOrder>& densities,
            MeseRange<T>& result) noexcept {
  // Insertion sort of a handful of pairs (stable), shifting instead of swapping: swapped
  // neighbours were reloaded as an 8-byte pair overlapping the store just made, a store-forwarding
  // stall per step (≈ 30 % of finish_peaks at m = 3).
  for (int i = 1; i < count; ++i) {
    const T phase = phases[i];
    if (!(phase < phases[i - 1])) continue;
    const T density = densities[i];
    int j = i;
    for (; j > 0 && phase < phases[j - 1]; --j) {
      phases[j] = phases[j - 1];
      densities[j] = densities[j - 1];
    }
    phases[j] = phase;
    densities[j] = density;
  }
  int kept = 0;
  const T dedupe = sizeof(T) >= 8 ? T(1e-9) : T(1e-5);
  for (int i = 0; i < count; ++i) {
    if (kept > 0 && phases[i] - result.peak_phase[kept - 1] < dedupe) continue;
    if (kept == kMaxOrder) break;
    result.peak_phase[kept] = phases[i];
    result.peak_density_of[kept] = densities[i];
    ++kept;
  }
  // A peak at 2π − tiny and one at tiny are the same point.
  if (kept > 1 && result.peak_phase[0] + T(kTwoPi) - result.peak_phase[kept - 1] < dedupe) --kept;
  result.peak_count = kept;
  if (kept == 0) {
    result.status = PixelStatus::no_return;
    return;
  }
  T max_density = 0;
  for (int i = 0; i < kept; ++i) max_density = std::max(max_density, result.peak_density_of[i]);
  result.max_density = max_density;
  const T threshold = static_cast<T>(options.relative_threshold) * max_density;
  for (int i = 0; i < kept; ++i) {
    if (result.peak_density_of[i] >= threshold) {
      result.phase_rad = result.peak_phase[i];
      result.peak_density = result.peak_density_of[i];
      break;
    }
  }
  result.range_m = options.base_frequency_hz > 0
                       ? static_cast<T>(phase_to_range(result.phase_rad, options.base_frequency_hz))
                       : T(0);
  result.status = model.status;
}

/// Grid tables for the FAST search: G = kFastGridPerOrder·m phases, cos/sin(l φ_g) for l = 1..m.
template <class T>
struct FastGrid {
  static constexpr int kMaxGrid = kFastGridPerOrder * kMaxOrder;
  // tables[m−1]: row l−1 holds cos(l φ_g), g = 0..8m−1 (then sin).
  std::array<std::array<T, kMaxGrid * kMaxOrder>, kMaxOrder> cos_table{};
  std::array<std::array<T, kMaxGrid * kMaxOrder>, kMaxOrder> sin_table{};
  FastGrid() noexcept {
    for (int m = 1; m <= kMaxOrder; ++m) {
      const int g_count = kFastGridPerOrder * m;
      for (int l = 1; l <= m; ++l)
        for (int g = 0; g < g_count; ++g) {
          const double angle = kTwoPi * static_cast<double>((l * g) % g_count) / g_count;
          cos_table[m - 1][(l - 1) * g_count + g] = static_cast<T>(std::cos(angle));
          sin_table[m - 1][(l - 1) * g_count + g] = static_cast<T>(std::sin(angle));
        }
    }
  }
};

template <class T>
const FastGrid<T>& fast_grid() noexcept {
  static const FastGrid<T> grid;
  return grid;
}

/// One pixel's candidates between grid search and choose(): peaks [0, count), lane_of[i] ≥ 0 for
/// a sampled minimum waiting in the lanes (phase holds its grid centre until then).
template <class T>
struct PixelPeaks {
  int count = 0;
  std::array<T, 3 * kMaxOrder> phases;  // [0, count) is written
  std::array<T, 3 * kMaxOrder> densities;
  std::array<int, 3 * kMaxOrder> lane_of;
};

/// D' sampled on the FAST grid with one cyclic guard cell on each side, and the candidate cells
/// as bits (bit g: D' changes sign − → + in [φ_g, φ_{g+1}], or g is a shoulder). Only D' is
/// needed: a minimum of D lies in every cell where D' changes sign from − to + (one cell brackets
/// it, the samples of D would need two), and the shoulders look at D' too.
template <int M, class T>
struct GridSamples {
  static constexpr int kGrid = kFastGridPerOrder * M;
  static constexpr int kWords = (kGrid + 63) / 64;
  std::array<T, kGrid + 2> d1;  ///< index g + 1 holds D'(φ_g), g = −1..G
  std::array<std::uint64_t, kWords> candidates;
  T at(int g) const noexcept { return d1[g + 1]; }
};

/// One pixel's D' on the grid and its candidate cells.
template <int M, class T>
void sample_pixel(const MeseModel<T>& model, GridSamples<M, T>& samples) noexcept {
  constexpr int m = M;
  constexpr int g_count = kFastGridPerOrder * m;
  const auto& grid = fast_grid<T>();
  const T* cos_t = grid.cos_table[m - 1].data();
  const T* sin_t = grid.sin_table[m - 1].data();
  T* d1g = samples.d1.data() + 1;
  // φ_{G−g} mirrors φ_g: cos lφ_{G−g} = cos lφ_g and sin lφ_{G−g} = −sin lφ_g, so two partial
  // sums over g = 0..G/2 give D' = P ∓ Q on the whole grid; the harmonics unroll (M is a
  // constant) and the g loop vectorizes.
  constexpr int half = g_count / 2;
  std::array<T, half + 1> mirrored_d1;
  std::array<T, M + 1> lcc, lsc;
  for (int l = 0; l <= M; ++l) {
    lcc[l] = T(l) * model.cos_coeff[l];
    lsc[l] = T(l) * model.sin_coeff[l];
  }
  for (int g = 0; g <= half; ++g) {
    T p = 0, q = 0;
    for (int l = 1; l <= M; ++l) {
      p += lsc[l] * cos_t[(l - 1) * g_count + g];
      q += lcc[l] * sin_t[(l - 1) * g_count + g];
    }
    d1g[g] = p - q;
    mirrored_d1[g] = p + q;
  }
  for (int g = 1; g < half; ++g) d1g[g_count - g] = mirrored_d1[g];
  d1g[-1] = d1g[g_count - 1];
  d1g[g_count] = d1g[0];
  // Candidate cells as one byte each (a loop the compiler vectorizes), packed to bit masks by
  // 8-byte loads; candidates are few, so the refinement only visits set bits.
  constexpr int kWords = GridSamples<M, T>::kWords;
  alignas(64) std::array<std::uint8_t, kWords * 64> flag{};
  for (int g = 0; g < g_count; ++g) {
    const bool crossing = (d1g[g] < 0) & (d1g[g + 1] >= 0);
    const bool rising = (d1g[g] < 0) & (d1g[g] >= d1g[g - 1]) & (d1g[g] >= d1g[g + 1]);
    const bool falling = (d1g[g] > 0) & (d1g[g] <= d1g[g - 1]) & (d1g[g] <= d1g[g + 1]);
    flag[g] = static_cast<std::uint8_t>(crossing | rising | falling);
  }
  samples.candidates.fill(0);
  for (int g8 = 0; g8 < g_count; g8 += 8) {
    std::uint64_t chunk;
    std::memcpy(&chunk, flag.data() + g8, sizeof(chunk));
    // Bytes are 0/1: gather bit 0 of each byte into 8 bits (multiply-shift trick).
    const std::uint64_t packed = (chunk * 0x0102040810204080ULL) >> 56;
    samples.candidates[g8 >> 6] |= packed << (g8 & 63);
  }
}

/// The pixels' lanes as GCC vectors (as refine_lanes).
using PixelVector = LaneVector<float, kBatchLanes>::type;
using PixelMaskVector = LaneVector<std::int32_t, kBatchLanes>::type;

/// sample_pixel for up to kBatchLanes pixels of order M at once, pixel i in SIMD lane i: the same
/// sums in the same order (so the same D' bits), but one vector instruction serves 16 pixels; per
/// pixel the grid loop had only G/2 + 1 = 8M + 1 points to vectorize over and went through the
/// stack (store-to-load stalls).
template <int M>
struct LaneGridSamples {
  static constexpr int kGrid = kFastGridPerOrder * M;
  static constexpr int kWords = GridSamples<M, float>::kWords;
  alignas(64) std::array<std::array<float, kBatchLanes>, kGrid + 2> d1;  ///< [g + 1][lane]
  std::array<std::array<std::uint64_t, kWords>, kBatchLanes> candidates;
};

template <int M>
void sample_lanes(std::span<const MeseModel<float>> models, const std::size_t* index, int count,
                  LaneGridSamples<M>& samples) noexcept {
  constexpr int g_count = kFastGridPerOrder * M;
  constexpr int half = g_count / 2;
  using V = PixelVector;
  const auto& grid = fast_grid<float>();
  const float* cos_t = grid.cos_table[M - 1].data();
  const float* sin_t = grid.sin_table[M - 1].data();
  std::array<V, M + 1> lcc, lsc;  // [0] unused
  for (int l = 1; l <= M; ++l) {
    alignas(64) std::array<float, kBatchLanes> c{}, s{};  // idle lanes: D' ≡ 0, no candidate
    for (int i = 0; i < count; ++i) {
      c[i] = float(l) * models[index[i]].cos_coeff[l];
      s[i] = float(l) * models[index[i]].sin_coeff[l];
    }
    std::memcpy(&lcc[l], c.data(), sizeof(V));
    std::memcpy(&lsc[l], s.data(), sizeof(V));
  }
  auto row = [&](int g) noexcept -> float* { return samples.d1[g + 1].data(); };
  auto store = [](float* to, V v) noexcept { std::memcpy(to, &v, sizeof(V)); };
  auto load = [](const float* from) noexcept {
    V v;
    std::memcpy(&v, from, sizeof(V));
    return v;
  };
  for (int g = 0; g <= half; ++g) {
    V p{}, q{};  // +0, as sample_pixel's T p = 0 (so an exact-zero D' keeps its sign)
    for (int l = 1; l <= M; ++l) {
      p += lsc[l] * cos_t[(l - 1) * g_count + g];
      q += lcc[l] * sin_t[(l - 1) * g_count + g];
    }
    store(row(g), p - q);
    if (g >= 1 && g < half) store(row(g_count - g), p + q);
  }
  store(row(-1), load(row(g_count - 1)));
  store(row(g_count), load(row(0)));
  // The candidate bits as 32-bit words in lanes (bit g & 31 of word g >> 5): a masked OR per grid
  // point, no branch, then each pixel's words are its lanes.
  using U = PixelMaskVector;
  constexpr int kWords32 = (g_count + 31) / 32;
  std::array<U, kWords32> bits;
  V left = load(row(-1));
  V centre = load(row(0));
  for (int w = 0; w < kWords32; ++w) {
    U word{};  // a register accumulator (not bits[w] in memory)
    for (int g = 32 * w; g < std::min(32 * w + 32, g_count); ++g) {
      const V right = load(row(g + 1));
      const V zero{};  // a literal 0 as sample_pixel compares with (also for ±inf samples)
      const U negative = centre < zero;
      const U crossing = negative & (right >= zero);
      const U rising = negative & (centre >= left) & (centre >= right);
      const U falling = (centre > zero) & (centre <= left) & (centre <= right);
      word |= (crossing | rising | falling) & std::int32_t(std::uint32_t(1) << (g & 31));
      left = centre;
      centre = right;
    }
    bits[w] = word;
  }
  for (int i = 0; i < kBatchLanes; ++i)
    for (int w = 0; w < LaneGridSamples<M>::kWords; ++w) {
      std::uint64_t word = std::uint32_t(bits[2 * w][i]);
      if (2 * w + 1 < kWords32) word |= std::uint64_t(std::uint32_t(bits[2 * w + 1][i])) << 32;
      samples.candidates[i][w] = word;
    }
}

/// The candidates of one pixel's samples (`d1(g)` = D'(φ_g), g = −1..G): sampled minima go to the
/// lanes while there is room (a degree-M trig polynomial has at most M minima; the scalar branch
/// only guards rounding-level extras), shoulders are refined on the spot.
template <int M, class T, int W, class D1>
void visit_candidates(const MeseModel<T>& model, const D1& d1,
                      const std::array<std::uint64_t, GridSamples<M, T>::kWords>& candidates,
                      PixelPeaks<T>& peaks, MinimumLanes<T, W>& lanes) noexcept {
  constexpr int m = M;
  constexpr int g_count = kFastGridPerOrder * m;
  constexpr int kWords = GridSamples<M, T>::kWords;
  const auto& grid = fast_grid<T>();
  const T* cos_t = grid.cos_table[m - 1].data();
  const T* sin_t = grid.sin_table[m - 1].data();
  const T spacing = static_cast<T>(kTwoPi) / static_cast<T>(g_count);
  auto& phases = peaks.phases;
  auto& densities = peaks.densities;
  auto& lane_of = peaks.lane_of;
  int count = 0;
  for (int word = 0; word < kWords; ++word) {
    std::uint64_t bits = candidates[word];
    while (bits != 0 && count < 2 * kMaxOrder) {
      const int g = word * 64 + std::countr_zero(bits);
      bits &= bits - 1;
      const T dl = d1(g - 1);
      const T dg = d1(g);
      const T dr = d1(g + 1);
      const T centre = static_cast<T>(g) * spacing;
      const T base_r = cos_t[g];  // row l = 1: cos φ_g, sin φ_g
      const T base_i = sin_t[g];
      T delta;
      if (dg < 0 && dr >= 0) {
        // D' − → + in the cell: start at the secant zero of D', then bracketed Newton on D'.
        const T start = spacing * (dg / (dg - dr));
        if (lanes.count == W) {
          delta =
              bracketed_minimum(model, base_r, base_i, start, T(0), spacing, 16, densities[count]);
          lane_of[count] = -1;
          phases[count++] = wrap_phase(centre + delta);
          continue;
        }
        lane_of[count] =
            lanes.template add<M, W == kPixelLanes>(model, base_r, base_i, start, T(0), spacing);
        phases[count++] = centre;  // + the lane's offset in finish_peaks
        continue;
      } else {
        // A shoulder: D' keeps its sign on the grid but its extremum approaches 0, so a minimum and
        // a maximum of D may hide inside one cell. Check D' at the parabola vertex of the samples.
        const bool rising_to_zero = dg < 0 && dg >= dl && dg >= dr;
        const bool falling_to_zero = dg > 0 && dg <= dl && dg <= dr;
        if (!rising_to_zero && !falling_to_zero) continue;
        const T curvature = dl - 2 * dg + dr;
        if (curvature == 0) continue;
        const T vertex = spacing * T(0.5) * (dl - dr) / curvature;
        if (!(std::abs(vertex) <= spacing)) continue;
        T ur, ui, dv, dv1, dv2;
        unit_near(base_r, base_i, vertex, ur, ui);
        derivatives_at_unit(model, ur, ui, dv, dv1, dv2);
        if (rising_to_zero && dv1 > 0) {  // D' − → + left of the vertex: a minimum of D
          delta = bracketed_minimum(model, base_r, base_i, T(0.5) * (vertex - spacing), -spacing,
                                    vertex, 16, densities[count]);
        } else if (falling_to_zero && dv1 < 0) {  // D' + → − → +: the minimum is right of it
          delta = bracketed_minimum(model, base_r, base_i, T(0.5) * (vertex + spacing), vertex,
                                    spacing, 16, densities[count]);
        } else {
          continue;
        }
      }
      lane_of[count] = -1;
      phases[count++] = wrap_phase(centre + delta);
    }
  }
  peaks.count = count;
}

/// The FAST grid search of one pixel for a compile-time order M = model.m (loops over harmonics
/// unroll, the grid length is a constant).
template <int M, class T, int W>
void collect_peaks(const MeseModel<T>& model, PixelPeaks<T>& peaks,
                   MinimumLanes<T, W>& lanes) noexcept {
  GridSamples<M, T> samples;
  sample_pixel<M>(model, samples);
  visit_candidates<M>(
      model, [&](int g) noexcept { return samples.at(g); }, samples.candidates, peaks, lanes);
}

/// After refine_lanes: take the lanes' minima (bracketed_minimum for unconverged ones), choose.
template <class T, int W>
void finish_peaks(const MeseModel<T>& model, const MeseRangeOptions& options, PixelPeaks<T>& peaks,
                  const MinimumLanes<T, W>& lanes, MeseRange<T>& result) noexcept {
  for (int i = 0; i < peaks.count; ++i) {
    const int lane = peaks.lane_of[i];
    if (lane < 0) continue;
    T delta = lanes.delta[lane];
    peaks.densities[i] = lanes.density[lane];
    if (!(lanes.last_step[lane] <= kConvergedStep<T>))
      delta = bracketed_minimum(model, lanes.base_r[lane], lanes.base_i[lane], delta,
                                lanes.lo[lane], lanes.hi[lane], 16, peaks.densities[i]);
    peaks.phases[i] = wrap_phase(peaks.phases[i] + delta);
  }
  choose(model, options, peaks.count, peaks.phases, peaks.densities, result);
}

template <int M, class T>
void fast_search(const MeseModel<T>& model, const MeseRangeOptions& options,
                 MeseRange<T>& result) noexcept {
  MinimumLanes<T, kPixelLanes> lanes;
  lanes.template clear<true>();
  PixelPeaks<T> peaks;
  collect_peaks<M>(model, peaks, lanes);
  if (lanes.count > 0) refine_lanes<M, true>(lanes, model);
  finish_peaks(model, options, peaks, lanes, result);
}

/// Pixel grids sampled 16 at a time in SIMD lanes up to this order (numbers: docs/core-methods.md).
/// Sampling m = 8 in lanes too made BM_MeseBatchPair/8 ≈ 20 % slower: from G = 16M ≳ 80 grid
/// points the per-pixel loops fill whole vectors themselves, and the lanes' 16-lane compares over
/// every grid point cost more than they save.
inline constexpr int kMaxLaneSampledOrder = 4;

/// Consecutive pixels of one order M: their minima share the refinement lanes; a pixel is
/// finished when the lanes it waits in have been refined (flush). Up to kMaxLaneSampledOrder the
/// grids of 16 valid pixels are sampled together first (sample_lanes).
template <int M>
void fast_search_run(std::span<const MeseModel<float>> models, const MeseRangeOptions& options,
                     std::span<MeseRange<float>> results) noexcept {
  constexpr int kLanes = kBatchLanes;
  MinimumLanes<float, kLanes> lanes;
  lanes.clear<false>();
  std::array<PixelPeaks<float>, kLanes> pending;
  std::array<std::size_t, kLanes> pending_index;
  int pending_count = 0;
  auto flush = [&]() noexcept {
    if (lanes.count > 0) refine_lanes<M, false>(lanes, models[0]);
    for (int i = 0; i < pending_count; ++i)
      finish_peaks(models[pending_index[i]], options, pending[i], lanes, results[pending_index[i]]);
    pending_count = 0;
    lanes.count = 0;  // stale lanes keep finite data of earlier pixels: harmless
  };
  if constexpr (M > kMaxLaneSampledOrder) {
    for (std::size_t p = 0; p < models.size(); ++p) {
      results[p] = MeseRange<float>{};
      if (!validate(models[p], options, results[p])) continue;
      if (lanes.count + M > kLanes || pending_count == kLanes) flush();
      pending_index[pending_count] = p;
      collect_peaks<M>(models[p], pending[pending_count++], lanes);
    }
  } else {
    LaneGridSamples<M> samples;
    std::array<std::size_t, kLanes> block;  // valid pixels whose grids are sampled together
    int block_count = 0;
    auto visit_block = [&]() noexcept {
      sample_lanes<M>(models, block.data(), block_count, samples);
      for (int i = 0; i < block_count; ++i) {
        const std::size_t p = block[i];
        if (lanes.count + M > kLanes || pending_count == kLanes) flush();
        pending_index[pending_count] = p;
        visit_candidates<M>(
            models[p], [&](int g) noexcept { return samples.d1[g + 1][i]; }, samples.candidates[i],
            pending[pending_count++], lanes);
      }
      block_count = 0;
    };
    for (std::size_t p = 0; p < models.size(); ++p) {
      results[p] = MeseRange<float>{};
      if (!validate(models[p], options, results[p])) continue;
      block[block_count++] = p;
      if (block_count == kLanes) visit_block();
    }
    if (block_count > 0) visit_block();
  }
  flush();
}

}  // namespace

template <class T>
MeseRange<T> mese_range_fast(const MeseModel<T>& model, const MeseRangeOptions& options) noexcept {
  MeseRange<T> result;
  if (!validate(model, options, result)) return result;
  switch (model.m) {
    case 1:
      fast_search<1>(model, options, result);
      break;
    case 2:
      fast_search<2>(model, options, result);
      break;
    case 3:
      fast_search<3>(model, options, result);
      break;
    case 4:
      fast_search<4>(model, options, result);
      break;
    case 5:
      fast_search<5>(model, options, result);
      break;
    case 6:
      fast_search<6>(model, options, result);
      break;
    case 7:
      fast_search<7>(model, options, result);
      break;
    case 8:
      fast_search<8>(model, options, result);
      break;
    default:
      result.status = PixelStatus::bad_parameter;
  }
  return result;
}

bool mese_range_fast_batch(std::span<const MeseModel<float>> models,
                           const MeseRangeOptions& options,
                           std::span<MeseRange<float>> results) noexcept {
  if (models.size() != results.size()) return false;
  std::size_t start = 0;
  while (start < models.size()) {
    // A run of consecutive pixels with the same order (fallback models have m = 0).
    const int m = models[start].m;
    std::size_t end = start + 1;
    while (end < models.size() && models[end].m == m) ++end;
    const auto run = models.subspan(start, end - start);
    const auto out = results.subspan(start, end - start);
    switch (m) {
      case 1:
        fast_search_run<1>(run, options, out);
        break;
      case 2:
        fast_search_run<2>(run, options, out);
        break;
      case 3:
        fast_search_run<3>(run, options, out);
        break;
      case 4:
        fast_search_run<4>(run, options, out);
        break;
      case 5:
        fast_search_run<5>(run, options, out);
        break;
      case 6:
        fast_search_run<6>(run, options, out);
        break;
      case 7:
        fast_search_run<7>(run, options, out);
        break;
      case 8:
        fast_search_run<8>(run, options, out);
        break;
      default:
        for (std::size_t p = 0; p < run.size(); ++p)
          out[p] = mese_range_fast<float>(run[p], options);
    }
    start = end;
  }
  return true;
}

MeseRange<double> mese_range_exact(const MeseModel<double>& model,
                                   const MeseRangeOptions& options) noexcept {
  MeseRange<double> result;
  if (!validate(model, options, result)) return result;
  std::array<Complex<double>, 2 * kMaxOrder + 1> coeffs{};
  const int degree = mese_critical_polynomial(model, coeffs);
  double largest = 0;
  for (int n = 0; n <= degree; ++n) largest = std::max(largest, std::abs(coeffs[n]));
  if (!(largest > 0)) {
    result.status = PixelStatus::no_return;  // D constant
    return result;
  }
  std::array<Complex<double>, kMaxPolynomialDegree> roots{};
  const int found = polynomial_roots<double>(
      std::span<const Complex<double>>(coeffs.data(), degree + 1), std::span(roots));
  if (found < 0) {
    result = mese_range_fast<double>(model, options);
    if (result.status == PixelStatus::ok) result.status = PixelStatus::numerical_failure;
    return result;
  }
  std::array<double, 3 * kMaxOrder> phases{};
  std::array<double, 3 * kMaxOrder> densities{};
  int count = 0;
  for (int i = 0; i < found; ++i) {
    const double radius = std::abs(roots[i]);
    if (!(std::abs(radius - 1.0) < 1e-3)) continue;
    double phi = std::arg(roots[i]);
    if (!refine_minimum(model, phi, 0.05, 8)) continue;  // a maximum of D or an inflection
    phases[count] = wrap_phase(phi);
    densities[count] = mese_density(model, phases[count]);
    ++count;
  }
  choose(model, options, count, phases, densities, result);
  return result;
}

template void mese_denominator_derivatives<float>(const MeseModel<float>&, float, float&, float&,
                                                  float&) noexcept;
template void mese_denominator_derivatives<double>(const MeseModel<double>&, double, double&,
                                                   double&, double&) noexcept;
template MeseRange<float> mese_range_fast<float>(const MeseModel<float>&,
                                                 const MeseRangeOptions&) noexcept;
template MeseRange<double> mese_range_fast<double>(const MeseModel<double>&,
                                                   const MeseRangeOptions&) noexcept;

}  // namespace tofpipe::core
