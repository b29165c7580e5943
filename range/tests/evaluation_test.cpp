// Accuracy regression through the evaluation library (issue 5 acceptance, small): the corner
// (sim/scenes/corner_range.yaml, seed 000 Fig. 12: diffuse multipath) and the mirror wall (Fig. 6:
// three sparse returns) at 64×48, one output frame, m = 4 at 23 MHz, shot noise on. Thresholds:
// the 320×240 measurement in docs/range.md plus margin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "tofpipe/range/evaluation.hpp"

namespace tofpipe::range {
namespace {

const MethodEvaluation& of(const EvaluationResult& r, core::Method method) {
  for (const auto& me : r.methods)
    if (me.method == method) return me;
  throw std::runtime_error("method missing");
}

EvaluationResult run(const char* scene, std::uint32_t m = 0, double frequency_hz = 0,
                     std::uint32_t max_sparse_returns = 0, std::vector<core::Method> methods = {}) {
  EvaluationOptions o;
  o.m = m;
  o.base_frequency_hz = frequency_hz;
  o.adaptive_max_sparse_returns = max_sparse_returns;
  o.methods = std::move(methods);
  o.scene_path = std::string(TOFPIPE_SOURCE_DIR "/sim/scenes/") + scene;
  o.width = 64;
  o.height = 48;
  o.frames = 1;
  o.calibration_takes = 8;
  o.threads = 2;
  const EvaluationResult r = evaluate(o);
  std::printf("%s", format_table(r).c_str());
  return r;
}

TEST(RangeEvaluation, CornerAdaptiveBeatsNaiveOnMultipath) {
  const EvaluationResult r = run("corner_range.yaml");
  ASSERT_GT(r.multipath_pixels, r.scene_pixels / 4);
  const auto& naive = of(r, core::Method::naive);
  const auto& adaptive = of(r, core::Method::adaptive);
  const auto& mese = of(r, core::Method::mese);
  // Measured at 64×48 (docs/range.md): naive 11.55 cm, MESE 1.20 cm, Pisarenko 2.55 cm,
  // adaptive 1.26 cm (the core's own adaptive policy: 2.32 cm). Thresholds: the measurement
  // with about 30 % margin; adaptive within 15 % of the best single method (issue 5: 10 % at
  // 320×240).
  EXPECT_GT(naive.multipath.mae_m, 0.09);
  EXPECT_LT(mese.multipath.mae_m, 0.016);
  EXPECT_LT(adaptive.multipath.mae_m, 0.017);
  EXPECT_GT(naive.multipath.mae_m, 7.0 * adaptive.multipath.mae_m);
  EXPECT_LT(adaptive.multipath.mae_m,
            1.15 * std::min(mese.multipath.mae_m, of(r, core::Method::pisarenko).multipath.mae_m));
  EXPECT_EQ(adaptive.all.flagged, 0.0);
  // Direct / indirect separation (RangeFrame direct as a share of b₀ against the truth's direct
  // share; the MESE's direct is the Christoffel mass at its peak, core/christoffel.hpp).
  // Measured at 64×48: MESE 0.048, adaptive 0.049, Pisarenko 0.084, naive 0.115 (|b₁|/b₀).
  EXPECT_LT(mese.direct_share_mae, 0.065);
  EXPECT_LT(adaptive.direct_share_mae, 0.065);
  EXPECT_LT(2.0 * adaptive.direct_share_mae, naive.direct_share_mae);
}

TEST(RangeEvaluation, MirrorWallMultipathCorrected) {
  // Three sparse returns per wall pixel (seed 000 Fig. 6). Measured at 64×48: naive 17.6 cm,
  // MESE 1.59 cm, Pisarenko 2.78 cm, adaptive 1.58 cm (docs/range.md).
  const EvaluationResult r = run("mirror_wall.yaml");
  const double adaptive = of(r, core::Method::adaptive).all.mae_m;
  EXPECT_GT(of(r, core::Method::naive).all.mae_m, 0.15);
  EXPECT_LT(of(r, core::Method::mese).all.mae_m, 0.021);
  EXPECT_LT(adaptive, 0.021);
  EXPECT_LT(of(r, core::Method::pisarenko).all.mae_m, 0.036);
  EXPECT_LT(adaptive, 1.15 * of(r, core::Method::mese).all.mae_m);
  // Direct share (as on the corner). Measured at 64×48: MESE 0.044, adaptive 0.045, Pisarenko
  // 0.078, naive 0.188.
  EXPECT_LT(of(r, core::Method::mese).direct_share_mae, 0.06);
  EXPECT_LT(of(r, core::Method::adaptive).direct_share_mae, 0.06);
  EXPECT_LT(of(r, core::Method::adaptive).direct_share_mae,
            of(r, core::Method::pisarenko).direct_share_mae);
}

TEST(RangeEvaluation, AtM4TheLiveSettingKeepsAdaptiveWithinTenPercentOfTheBest) {
  // The sim launch files run adaptive with adaptive_max_sparse_returns = 1 (single-return fits
  // only; the default max(1, m − 2) = 2 at m = 4 fits two returns per pixel and runs at ≈ 6 fps,
  // docs/range.md). Issue 5's second configuration, m = 4 at 16 MHz: adaptive stays within 10 %
  // of the best single method on both reference scenes. Measured at 64×48: mirror wall MESE
  // 1.87 / Pisarenko 3.16 / adaptive 1.87 cm; corner 1.59 / 3.22 / 1.61 cm (default K_max: 1.83
  // and 1.66 cm).
  const std::vector<core::Method> methods = {core::Method::mese, core::Method::pisarenko,
                                             core::Method::adaptive};
  for (const char* scene : {"mirror_wall.yaml", "corner_range.yaml"}) {
    const EvaluationResult r = run(scene, 4, 16e6, 1, methods);
    EXPECT_EQ(r.adaptive_max_sparse_returns, 1u);
    const double best =
        std::min(of(r, core::Method::mese).all.mae_m, of(r, core::Method::pisarenko).all.mae_m);
    EXPECT_LT(of(r, core::Method::adaptive).all.mae_m, 1.10 * best) << scene;
    EXPECT_LT(of(r, core::Method::adaptive).all.mae_m, 0.02) << scene;
  }
  // More sparse returns than m is a usage error naming the option.
  try {
    run("corner_range.yaml", 3, 23e6, 5, {core::Method::adaptive});
    ADD_FAILURE() << "K_max 5 at m = 3 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--max-sparse-returns"), std::string::npos) << e.what();
  }
  // 0 resolves to max(1, m − 2): the solver's value is reported.
  EXPECT_EQ(
      run("corner_range.yaml", 4, 16e6, 0, {core::Method::adaptive}).adaptive_max_sparse_returns,
      2u);
}

TEST(RangeEvaluation, BadSceneIsAnInvalidArgument) {
  EvaluationOptions o;
  o.scene_path = "/nonexistent/scene.yaml";
  EXPECT_THROW(evaluate(o), std::invalid_argument);
}

}  // namespace
}  // namespace tofpipe::range
