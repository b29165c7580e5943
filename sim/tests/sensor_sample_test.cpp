// The lockstep noise kernel (sim/src/sensor_sample.hpp) against its scalar reference: for every
// sensor regime (fused shot + read noise, Poisson + small read noise, no shot noise, no read
// noise) and any number of active lanes, sample_lanes() must give each lane exactly the DN that
// sample() gives its stream on its own, the same clip count, and leave each generator where the
// scalar draws leave it (so a row cut into chunks is still one stream). The means mix every
// branch: below and above kPoissonExactBelow (30 e), zero, negative, NaN, above kMaxElectrons,
// around the full well and the ADC maximum. The distributions themselves are checked in
// sensor_noise_test.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "../src/noise.hpp"
#include "../src/sensor_sample.hpp"

namespace tofpipe::sim::detail {
namespace {

/// Means [e] for lane `lane`: a deterministic mix of every regime.
std::vector<float> lane_means(unsigned lane, std::size_t count) {
  Xoshiro256pp pick(hash_key({11, lane}));
  std::vector<float> out(count);
  for (float& v : out) {
    const double u = pick.uniform();
    const std::uint64_t kind = pick() % 16;
    switch (kind) {
      case 0:
        v = 0.0f;
        break;
      case 1:
        v = -5.0f;
        break;
      case 2:
        v = std::numeric_limits<float>::quiet_NaN();
        break;
      case 3:
        v = 1e20f;
        break;
      case 4:
        v = float(30.0 * u);
        break;  // Poisson inversion
      case 5:
        v = 29.999f + float(u) * 0.002f;
        break;  // the regime edge
      case 6:
        v = float(19000.0 + 2000.0 * u);
        break;  // around the full well (20000 e)
      case 7:
        v = float(3900.0 + 400.0 * u);
        break;  // around the ADC maximum (4095 DN)
      default:
        v = float(30.0 + 5000.0 * u);
        break;  // the common case: fused normal
    }
  }
  return out;
}

struct Regime {
  const char* name;
  double read_noise;
  bool shot;
};

void check_regime(const Regime& r, double conversion_gain) {
  const SampleParams p = sample_params(conversion_gain, 64.0, 20000.0, r.read_noise, r.shot, 4095);
  for (unsigned active = 1; active <= kLanes; ++active) {
    for (const std::size_t count :
         {std::size_t(0), std::size_t(1), std::size_t(37), std::size_t(640)}) {
      SCOPED_TRACE(std::string(r.name) + ", active " + std::to_string(active) + ", count " +
                   std::to_string(count));
      std::vector<float> mu(kLanes * count, 0.0f);
      std::vector<std::vector<float>> means(kLanes);
      LaneStreams lanes;
      std::vector<Xoshiro256pp> reference;
      for (unsigned j = 0; j < kLanes; ++j) {
        means[j] = lane_means(j, count);
        for (std::size_t i = 0; i < count; ++i) mu[i * kLanes + j] = means[j][i];
        const Xoshiro256pp rng(hash_key({3, active, j}));
        lanes.set(j, rng);
        reference.push_back(rng);
      }
      const std::uint16_t kUntouched = 0xBEEF;
      std::vector<std::uint16_t> dn(kLanes * count, kUntouched);
      const std::uint32_t clipped = sample_lanes(mu.data(), count, active, p, lanes, dn.data());

      std::uint32_t expected_clipped = 0;
      std::size_t mismatches = 0;
      for (unsigned j = 0; j < kLanes; ++j) {
        for (std::size_t i = 0; i < count; ++i) {
          if (j >= active) {
            mismatches += dn[i * kLanes + j] != kUntouched;
            continue;
          }
          std::uint16_t want = 0;
          expected_clipped += sample(clamp_mean(means[j][i]), p, reference[j], want) ? 1u : 0u;
          mismatches += dn[i * kLanes + j] != want;
        }
        // The generator ends where the scalar draws leave it (an idle lane does not move).
        EXPECT_EQ(lanes.get(j).state(), reference[j].state()) << "lane " << j;
      }
      EXPECT_EQ(mismatches, 0u);
      EXPECT_EQ(clipped, expected_clipped);
    }
  }
}

TEST(SensorSample, LanesMatchTheScalarReference) {
  check_regime({"fused shot + read noise 6 e", 6.0, true}, 5.0);
  check_regime({"Poisson + read noise 0.5 e", 0.5, true}, 5.0);
  check_regime({"shot noise only", 0.0, true}, 1.0);
  check_regime({"read noise only", 6.0, false}, 5.0);
  check_regime({"noise free", 0.0, false}, 5.0);
}

// A row cut into chunks draws the same numbers as the row in one piece (the lanes' generators
// carry over): what expose_rows relies on for rows wider than its buffers.
TEST(SensorSample, ChunksContinueTheStreams) {
  const SampleParams p = sample_params(5.0, 64.0, 20000.0, 6.0, true, 4095);
  constexpr std::size_t kCount = 300;
  std::vector<float> mu(kLanes * kCount);
  for (unsigned j = 0; j < kLanes; ++j) {
    const auto m = lane_means(j, kCount);
    for (std::size_t i = 0; i < kCount; ++i) mu[i * kLanes + j] = m[i];
  }
  LaneStreams whole, cut;
  for (unsigned j = 0; j < kLanes; ++j) {
    whole.set(j, Xoshiro256pp(hash_key({5, j})));
    cut.set(j, Xoshiro256pp(hash_key({5, j})));
  }
  std::vector<std::uint16_t> a(kLanes * kCount), b(kLanes * kCount);
  const std::uint32_t ca = sample_lanes(mu.data(), kCount, kLanes, p, whole, a.data());
  std::uint32_t cb = sample_lanes(mu.data(), 123, kLanes, p, cut, b.data());
  cb +=
      sample_lanes(mu.data() + 123 * kLanes, kCount - 123, kLanes, p, cut, b.data() + 123 * kLanes);
  EXPECT_EQ(a, b);
  EXPECT_EQ(ca, cb);
}

}  // namespace
}  // namespace tofpipe::sim::detail
