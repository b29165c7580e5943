// Ziggurat tables and slow path (noise.hpp; Marsaglia & Tsang 2000, "The Ziggurat Method for
// Generating Random Variables", J. Stat. Softw. 5(8), 128 layers, r = 3.442619855899,
// v = 9.91256303526217e-3).
#include "noise.hpp"

namespace tofpipe::sim::detail {

namespace {
constexpr double kTailStart = 3.442619855899;       // r: start of the tail [σ]
constexpr double kLayerArea = 9.91256303526217e-3;  // v: area of each layer

ZigguratTables make_ziggurat() noexcept {
  ZigguratTables t;
  const double m1 = 2147483648.0;  // 2^31: |hz| range
  double dn = kTailStart;
  double tn = dn;
  const double q = kLayerArea / std::exp(-0.5 * dn * dn);
  t.k[0] = std::uint32_t(dn / q * m1);
  t.k[1] = 0;
  t.w[0] = float(q / m1);
  t.w[127] = float(dn / m1);
  t.f[0] = 1.0f;
  t.f[127] = float(std::exp(-0.5 * dn * dn));
  for (int i = 126; i >= 1; --i) {
    dn = std::sqrt(-2.0 * std::log(kLayerArea / dn + std::exp(-0.5 * dn * dn)));
    t.k[i + 1] = std::uint32_t(dn / tn * m1);
    tn = dn;
    t.f[i] = float(std::exp(-0.5 * dn * dn));
    t.w[i] = float(dn / m1);
  }
  return t;
}
}  // namespace

const ZigguratTables kZiggurat = make_ziggurat();

float normal_slow(Xoshiro256pp& rng, std::int32_t hz, std::uint32_t iz) noexcept {
  for (;;) {
    if (iz == 0) {  // the tail beyond r (Marsaglia 1964)
      double x, y;
      do {
        x = -std::log(rng.uniform()) / kTailStart;
        y = -std::log(rng.uniform());
      } while (y + y < x * x);
      return float(hz > 0 ? kTailStart + x : -kTailStart - x);
    }
    const double x = double(hz) * double(kZiggurat.w[iz]);
    if (double(kZiggurat.f[iz]) + rng.uniform() * double(kZiggurat.f[iz - 1] - kZiggurat.f[iz]) <
        std::exp(-0.5 * x * x))
      return float(x);
    const std::uint64_t r = rng();
    hz = std::int32_t(std::uint32_t(r >> 32));
    iz = std::uint32_t(r) & 127u;
    const std::uint32_t magnitude = hz < 0 ? std::uint32_t(-(std::int64_t(hz))) : std::uint32_t(hz);
    if (magnitude < kZiggurat.k[iz]) return float(hz) * kZiggurat.w[iz];
  }
}

}  // namespace tofpipe::sim::detail
