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

/// h at the phase with unit vector (ur, ui): scale / |Σ q_k e^{−ikφ}|² (Horner, accurate near the
/// near-zeros of D that make sharp peaks).
template <class T>
T density_at_unit(const MeseModel<T>& model, T ur, T ui) noexcept {
  const T wr = ur;
  const T wi = -ui;
  T pr = model.q[model.m].real();
  T pi = model.q[model.m].imag();
  for (int k = model.m - 1; k >= 0; --k) {
    const T nr = pr * wr - pi * wi + model.q[k].real();
    pi = pr * wi + pi * wr + model.q[k].imag();
    pr = nr;
  }
  const T floor =
      model.cos_coeff[0] * std::numeric_limits<T>::epsilon() * std::numeric_limits<T>::epsilon();
  return model.scale / std::max(pr * pr + pi * pi, floor);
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
      coeffs[m + j - k] += std::conj(model.q[j]) * model.q[k] * static_cast<double>(j - k);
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

/// Refinement of every sampled minimum of one pixel at once: lane i holds one minimum (offset
/// delta from its grid centre, unit vector of the centre, bracket [lo, hi]). A fixed number of
/// safeguarded Newton steps (as in bracketed_minimum, written without branches) runs on all lanes
/// together, so the ~3.7 minima per pixel (most of them side lobes) cost one latency chain instead
/// of one each, and the loops over lanes vectorize. Lanes whose last step was not a small Newton
/// step are finished by bracketed_minimum.
/// A degree-m trig polynomial has at most m local minima, so kMaxOrder lanes always suffice (the
/// overflow branch below only guards rounding-level extra sample minima).
inline constexpr int kLanes = kMaxOrder;
inline constexpr int kLaneIterations = 2;

template <class T>
struct MinimumLanes {
  alignas(64) std::array<T, kLanes> base_r;
  alignas(64) std::array<T, kLanes> base_i;
  alignas(64) std::array<T, kLanes> delta;
  alignas(64) std::array<T, kLanes> lo;
  alignas(64) std::array<T, kLanes> hi;
  alignas(64) std::array<T, kLanes> last_step;  ///< |Newton step| of the last iteration, or ∞
  alignas(64) std::array<T, kLanes> density;
};

/// One lane per minimum, as a GCC vector (the loops over lanes must become SIMD instructions; left
/// to the auto-vectorizer, the fully unrolled lane loops stayed scalar).
template <class T>
struct LaneVector;
template <>
struct LaneVector<float> {
  typedef float type __attribute__((vector_size(kLanes * sizeof(float))));
};
template <>
struct LaneVector<double> {
  typedef double type __attribute__((vector_size(kLanes * sizeof(double))));
};

template <int M, class T>
void refine_lanes(const MeseModel<T>& model, MinimumLanes<T>& lanes) noexcept {
  using V = typename LaneVector<T>::type;
  static_assert(sizeof(V) == kLanes * sizeof(T));
  V base_r, base_i, delta, lo, hi, last_step;
  std::memcpy(&base_r, lanes.base_r.data(), sizeof(V));
  std::memcpy(&base_i, lanes.base_i.data(), sizeof(V));
  std::memcpy(&delta, lanes.delta.data(), sizeof(V));
  std::memcpy(&lo, lanes.lo.data(), sizeof(V));
  std::memcpy(&hi, lanes.hi.data(), sizeof(V));
  last_step = delta * T(0) + std::numeric_limits<T>::infinity();
  // (cos, sin) of centre + δ per lane (unit_near's Taylor series, |δ| ≤ 0.4).
  auto unit = [&](V& ur, V& ui) noexcept {
    const V q = delta * delta;
    const V c =
        T(1) - q * (T(0.5) - q * (T(1) / T(24) - q * (T(1) / T(720) - q * (T(1) / T(40320)))));
    const V s = delta * (T(1) - q * (T(1) / T(6) - q * (T(1) / T(120) - q * (T(1) / T(5040)))));
    ur = base_r * c - base_i * s;
    ui = base_r * s + base_i * c;
  };
  for (int it = 0; it < kLaneIterations; ++it) {
    V ur, ui;
    unit(ur, ui);
    V d = delta * T(0) + model.cos_coeff[0];
    V d1 = delta * T(0);
    V d2 = delta * T(0);
    V er = ur, ei = ui;
    for (int l = 1; l <= M; ++l) {
      const T cl = model.cos_coeff[l];
      const T sl = model.sin_coeff[l];
      const V c = cl * er + sl * ei;
      const V s = sl * er - cl * ei;
      d += c;
      d1 += T(l) * s;
      d2 -= T(l * l) * c;
      if (l < M) {
        const V nr = er * ur - ei * ui;
        ei = er * ui + ei * ur;
        er = nr;
      }
    }
    const auto rising = d1 > T(0);  // D' > 0: the minimum is left of δ
    lo = rising ? lo : delta;
    hi = rising ? delta : hi;
    // d2 > 0 keeps a maximum of D from attracting Newton; the division is guarded so that no lane
    // produces inf/NaN.
    const auto convex = d2 > T(0);
    const V step = convex ? d1 / (convex ? d2 : delta * T(0) + T(1)) : delta * T(0);
    const V next = delta - step;
    const auto newton = convex & (next >= lo) & (next <= hi);
    delta = newton ? next : T(0.5) * (lo + hi);
    const V magnitude = step < T(0) ? -step : step;
    last_step = newton ? magnitude : delta * T(0) + std::numeric_limits<T>::infinity();
  }
  // h at the final offsets: Horner in e^{−iφ} (accurate near the near-zeros of D).
  V ur, ui;
  unit(ur, ui);
  V pr = delta * T(0) + model.q[M].real();
  V pi = delta * T(0) + model.q[M].imag();
  for (int k = M - 1; k >= 0; --k) {
    const V nr = pr * ur + pi * ui + model.q[k].real();  // (pr + i pi)(ur − i ui) + q_k
    pi = pi * ur - pr * ui + model.q[k].imag();
    pr = nr;
  }
  const T floor =
      model.cos_coeff[0] * std::numeric_limits<T>::epsilon() * std::numeric_limits<T>::epsilon();
  const V norm = pr * pr + pi * pi;
  const V density = model.scale / (norm > floor ? norm : delta * T(0) + floor);
  std::memcpy(lanes.delta.data(), &delta, sizeof(V));
  std::memcpy(lanes.lo.data(), &lo, sizeof(V));
  std::memcpy(lanes.hi.data(), &hi, sizeof(V));
  std::memcpy(lanes.last_step.data(), &last_step, sizeof(V));
  std::memcpy(lanes.density.data(), &density, sizeof(V));
}

/// A Newton step this small leaves an error of order step² · |D‴/D″| below float rounding of
/// the phase (D‴/D″ ≲ 1/width of the sharpest peak the biasing allows).
template <class T>
inline constexpr T kConvergedStep = sizeof(T) >= 8 ? T(1e-9) : T(2e-5);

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
  for (int i = 1; i < count; ++i)  // insertion sort of a handful of pairs
    for (int j = i; j > 0 && phases[j] < phases[j - 1]; --j) {
      std::swap(phases[j], phases[j - 1]);
      std::swap(densities[j], densities[j - 1]);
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

/// The FAST search for a compile-time order M = model.m (loops over harmonics unroll, the grid
/// length is a constant).
template <int M, class T>
void fast_search(const MeseModel<T>& model, const MeseRangeOptions& options,
                 MeseRange<T>& result) noexcept {
  constexpr int m = M;
  constexpr int g_count = kFastGridPerOrder * m;
  const auto& grid = fast_grid<T>();
  const T* cos_t = grid.cos_table[m - 1].data();
  const T* sin_t = grid.sin_table[m - 1].data();
  // Samples with one cyclic guard cell on each side (index g + 1 holds φ_g), so the neighbour
  // tests need no modulo.
  std::array<T, FastGrid<T>::kMaxGrid + 2> d;
  std::array<T, FastGrid<T>::kMaxGrid + 2> d1;  // D'(φ_g)
  T* dg = d.data() + 1;
  T* d1g = d1.data() + 1;
  // φ_{G−g} mirrors φ_g: cos lφ_{G−g} = cos lφ_g and sin lφ_{G−g} = −sin lφ_g, so four partial
  // sums over g = 0..G/2 give D = c₀ + C ± S and D' = P ∓ Q on the whole grid (half the FMAs);
  // the harmonics unroll (M is a constant) and the g loop vectorizes.
  constexpr int half = g_count / 2;
  std::array<T, half + 1> mirrored_d;
  std::array<T, half + 1> mirrored_d1;
  std::array<T, M + 1> cc, sc, lcc, lsc;
  for (int l = 0; l <= M; ++l) {
    cc[l] = model.cos_coeff[l];
    sc[l] = model.sin_coeff[l];
    lcc[l] = T(l) * cc[l];
    lsc[l] = T(l) * sc[l];
  }
  for (int g = 0; g <= half; ++g) {
    T c = 0, s = 0, p = 0, q = 0;
    for (int l = 1; l <= M; ++l) {
      const T cr = cos_t[(l - 1) * g_count + g];
      const T sr = sin_t[(l - 1) * g_count + g];
      c += cc[l] * cr;
      s += sc[l] * sr;
      p += lsc[l] * cr;
      q += lcc[l] * sr;
    }
    dg[g] = cc[0] + c + s;
    d1g[g] = p - q;
    mirrored_d[g] = cc[0] + c - s;
    mirrored_d1[g] = p + q;
  }
  for (int g = 1; g < half; ++g) {
    dg[g_count - g] = mirrored_d[g];
    d1g[g_count - g] = mirrored_d1[g];
  }
  dg[-1] = dg[g_count - 1];
  dg[g_count] = dg[0];
  d1g[-1] = d1g[g_count - 1];
  d1g[g_count] = d1g[0];
  // Candidate cells as one byte each (a loop the compiler vectorizes), packed to bit masks by
  // 8-byte loads; candidates are few, so the refinement below only visits set bits.
  constexpr int kWords = (FastGrid<T>::kMaxGrid + 63) / 64;
  alignas(64) std::array<std::uint8_t, kWords * 64> flag{};
  for (int g = 0; g < g_count; ++g) {
    const bool minimum = (dg[g] < dg[g - 1]) & (dg[g] <= dg[g + 1]);
    const bool rising = (d1g[g] < 0) & (d1g[g] >= d1g[g - 1]) & (d1g[g] >= d1g[g + 1]);
    const bool falling = (d1g[g] > 0) & (d1g[g] <= d1g[g - 1]) & (d1g[g] <= d1g[g + 1]);
    flag[g] = static_cast<std::uint8_t>(minimum | rising | falling);
  }
  std::array<std::uint64_t, kWords> candidates{};
  for (int g8 = 0; g8 < g_count; g8 += 8) {
    std::uint64_t chunk;
    std::memcpy(&chunk, flag.data() + g8, sizeof(chunk));
    // Bytes are 0/1: gather bit 0 of each byte into 8 bits (multiply-shift trick).
    const std::uint64_t packed = (chunk * 0x0102040810204080ULL) >> 56;
    candidates[g8 >> 6] |= packed << (g8 & 63);
  }
  const T spacing = static_cast<T>(kTwoPi) / static_cast<T>(g_count);
  std::array<T, 3 * kMaxOrder> phases;  // [0, count) is written
  std::array<T, 3 * kMaxOrder> densities;
  // Sampled minima go to the lanes (lane_of[i] ≥ 0); shoulders are refined on the spot.
  MinimumLanes<T> lanes;
  for (int i = 0; i < kLanes; ++i) {  // idle lanes: a harmless point (the phase 0)
    lanes.base_r[i] = 1;
    lanes.base_i[i] = 0;
    lanes.delta[i] = 0;
    lanes.lo[i] = -spacing;
    lanes.hi[i] = spacing;
  }
  std::array<int, 3 * kMaxOrder> lane_of;  // [0, count) is written
  int lane_count = 0;
  int count = 0;
  for (int word = 0; word < kWords; ++word) {
    std::uint64_t bits = candidates[word];
    while (bits != 0 && count < 2 * kMaxOrder) {
      const int g = word * 64 + std::countr_zero(bits);
      bits &= bits - 1;
      const int gl = g - 1;
      const int gr = g + 1;
      const auto& dd = dg;
      const auto& dd1 = d1g;
      const T centre = static_cast<T>(g) * spacing;
      const T base_r = cos_t[g];  // row l = 1: cos φ_g, sin φ_g
      const T base_i = sin_t[g];
      T delta;
      if (dd[g] < dd[gl] && dd[g] <= dd[gr]) {
        // A sampled minimum: parabola through the three samples, then bracketed Newton on D'.
        const T curvature = dd[gl] - 2 * dd[g] + dd[gr];
        T start = 0;
        if (curvature > 0) start = spacing * T(0.5) * (dd[gl] - dd[gr]) / curvature;
        if (lane_count == kLanes) {
          delta = bracketed_minimum(model, base_r, base_i, start, -spacing, spacing, 16,
                                    densities[count]);
          lane_of[count] = -1;
          phases[count++] = wrap_phase(centre + delta);
          continue;
        }
        lane_of[count] = lane_count;
        lanes.base_r[lane_count] = base_r;
        lanes.base_i[lane_count] = base_i;
        lanes.delta[lane_count] = start;
        ++lane_count;
        phases[count++] = centre;  // + the lane's offset below
        continue;
      } else {
        // A shoulder: D' keeps its sign on the grid but its extremum approaches 0, so a minimum and
        // a maximum of D may hide inside one cell. Check D' at the parabola vertex of the samples.
        const bool rising_to_zero = dd1[g] < 0 && dd1[g] >= dd1[gl] && dd1[g] >= dd1[gr];
        const bool falling_to_zero = dd1[g] > 0 && dd1[g] <= dd1[gl] && dd1[g] <= dd1[gr];
        if (!rising_to_zero && !falling_to_zero) continue;
        const T curvature = dd1[gl] - 2 * dd1[g] + dd1[gr];
        if (curvature == 0) continue;
        const T vertex = spacing * T(0.5) * (dd1[gl] - dd1[gr]) / curvature;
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
  if (lane_count > 0) {
    refine_lanes<M>(model, lanes);
    for (int i = 0; i < count; ++i) {
      const int lane = lane_of[i];
      if (lane < 0) continue;
      T delta = lanes.delta[lane];
      densities[i] = lanes.density[lane];
      if (!(lanes.last_step[lane] <= kConvergedStep<T>))
        delta = bracketed_minimum(model, lanes.base_r[lane], lanes.base_i[lane], delta,
                                  lanes.lo[lane], lanes.hi[lane], 16, densities[i]);
      phases[i] = wrap_phase(phases[i] + delta);
    }
  }
  choose(model, options, count, phases, densities, result);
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
