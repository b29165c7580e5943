// cos and sin of a GCC float vector, lane by lane, as one vector polynomial: shared by the SIMD
// passes that need the unit vector of a per-pixel phase (error_bounds_batch.cpp: the confidence
// at the reported range; christoffel.cpp: the mass a return there can carry). Private to
// core/src; GCC vector extensions only.
#pragma once

#include <cmath>
#include <numbers>

namespace tofpipe::core::detail {

/// cos θ and sin θ per lane: Cephes sinf/cosf (reduction by π/4 in three parts, degree-7/8
/// minimax polynomials; ≈ 1 ulp for |θ| ≤ 8192). Any lane outside that range (or not finite)
/// sends the whole pass to libm, which this replaces bit-for-bit up to that rounding.
template <class Vec>
void lane_sincos(Vec theta, Vec& cos_out, Vec& sin_out) noexcept {
  constexpr int kLanes = static_cast<int>(sizeof(Vec) / sizeof(float));
  typedef int Mask __attribute__((vector_size(sizeof(Vec))));
  const Vec x = theta < 0.0f ? -theta : theta;
  bool in_range = true;
  for (int l = 0; l < kLanes; ++l) in_range = in_range && x[l] <= 8192.0f;  // false for NaN
  if (!in_range) {
    for (int l = 0; l < kLanes; ++l) {
      cos_out[l] = std::cos(theta[l]);
      sin_out[l] = std::sin(theta[l]);
    }
    return;
  }
  typedef int IVec __attribute__((vector_size(sizeof(Vec))));
  IVec j = __builtin_convertvector(x * float(4.0 / std::numbers::pi), IVec);
  j = (j + 1) & ~1;  // the even octant boundary nearest below or at x·4/π + 1
  const Vec y = __builtin_convertvector(j, Vec);
  const Vec z =
      ((x - y * 0.78515625f) - y * 2.4187564849853515625e-4f) - y * 3.77489497744594108e-8f;
  const Vec zz = z * z;
  const Vec c =
      ((2.443315711809948e-5f * zz - 1.388731625493765e-3f) * zz + 4.166664568298827e-2f) * zz *
          zz -
      0.5f * zz + 1.0f;
  const Vec s = ((-1.9515295891e-4f * zz + 8.3321608736e-3f) * zz - 1.6666654611e-1f) * zz * z + z;
  const IVec quadrant = (j >> 1) & 3;
  // quadrant 0: (c, s); 1: (−s, c); 2: (−c, −s); 3: (s, −c) as (cos, sin).
  const Mask swap = (quadrant & 1) != 0;
  Vec cv = swap ? s : c, sv = swap ? c : s;
  cv = (quadrant == 1) | (quadrant == 2) ? -cv : cv;
  sv = quadrant >= 2 ? -sv : sv;
  sin_out = theta < 0.0f ? -sv : sv;
  cos_out = cv;
}

}  // namespace tofpipe::core::detail
