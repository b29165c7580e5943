// Issue 5, acceptance "Stability": "a region at 10:1 SNR and a saturated patch give flagged
// pixels and no NaN in any output". In process, without RouDi, on sim/scenes/stability.yaml at
// 160 × 120 (the scene's 320 × 240 halved; same field of view, so the same regions):
//   sim::Simulator → calibration::CalibrationPipeline (table recorded in sim/scenes/
//   calibration.yaml with the scene's camera, as `tofpipe calibrate` and range/src/evaluation.cpp
//   do) → range::RangePipeline for every method → RangeFrame + PointCloud → FrameFileWriter
//   (EXR, PNG, PCD, PLY) → the files read back (sim::read_exr, PCL's readers).
//
// Regions come from the simulator's ground truth of the static scene, eroded by 2 px (edges are
// mixed pixels, and the calibration's 0.6 px Gaussian reaches one pixel further):
//   sky     no return in the truth (zero signal)                 → no_signal / no_return
//   bright  truth range < 2 m (the sign at 1 m: buckets clip)    → saturated, cloud valid 0
//   dark    the wall-distance pixels whose albedo (truth direct · r³, the 1/r² · cos = x/r falloff
//           of a fronto-parallel plane taken out) is < ¼ of the wall's: the 10:1 patch
//   normal  the rest of the wall                                 → ok / biased, small error
//
// SNR (the "10:1"): per pixel, b_1 of K = 16 single-take calibrated MomentFrames (the pipeline's
// default calibration config: 0.6 px smoothing, biasing on), complex mean b̄ and variance
// σ² = Σ_k |b_k − b̄|² / (K − 1) (both quadratures); region SNR = mean_p |b̄_p| / sqrt(mean_p σ²_p).
// Asserted 10 ± 2 for the dark patch at the scene's capture (m = 3 at 23 MHz).
//
// What the 10:1 region should give (decided here, docs/pipeline.md "Stability"): a 10:1 moment is
// a usable measurement (phase noise ≈ 1/(√2·SNR) = 0.07 rad ≈ 7 cm at 23 MHz), so a user expects
// it to be ranged, not dropped: ≥ 90 % valid, median error < 10 cm, a mean confidence below the
// normal wall's, and wrong returns (> 30 cm) marked by low confidence (< 5 % of the pixels with
// confidence ≥ 0.5 are wrong).
//
// Zero signal: with the calibration's default settings the sky is flagged no_signal for every
// method: the calibration compares the measured |b_0| with k = 5 times its own noise σ(b_0),
// computed per pixel from the raw buckets through the sensor noise model (docs/calibration.md
// "No signal"; the sensor values are the scene camera's). An empty pixel's |b_0| is pure noise
// (Rayleigh, ≈ 4 DN), which a fixed floor of 1 DN (min_b0_signal, the former test) did not catch.
//
// two_dirac needs m ≥ 4: at the scene's m = 3 its prepare() must refuse with a clear message, and
// the whole chain runs a second time at m = 4, f = 20 MHz (80 MHz, inside the OPT8241 light limit)
// for every method including two_dirac.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <unistd.h>

#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/calibration/calibration_table.hpp"
#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/core/batch.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/outputs/file_writer.hpp"
#include "tofpipe/range/range_pipeline.hpp"
#include "tofpipe/sim/exr_image.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/simulator.hpp"

namespace {

namespace fs = std::filesystem;
using tofpipe::core::Method;
using tofpipe::core::PixelStatus;
namespace msgs = tofpipe::msgs;
namespace sim = tofpipe::sim;
namespace calibration = tofpipe::calibration;
namespace range = tofpipe::range;
namespace outputs = tofpipe::outputs;

constexpr std::uint32_t kWidth = 160;
constexpr std::uint32_t kHeight = 120;
constexpr std::size_t kPixels = std::size_t(kWidth) * kHeight;
constexpr std::uint32_t kSnrTakes = 16;                      // K single-take frames for the SNR
constexpr std::uint32_t kCalibrationTakes = 20;              // `tofpipe calibrate`'s default
constexpr std::uint64_t kFirstCalibrationFrame = 1'000'000;  // as tofpipe calibrate
constexpr int kErosionPx = 2;
// Share of the 10:1 patch the no-signal test may flag: its b_0 (the low-frequency quads) is at
// SNR ≈ 7 per pixel, not 10, so k = 5 flags a few % (docs/pipeline.md "Stability").
constexpr double kDarkNoSignalShare = 0.05;
// A consumer that trusts only pixels with confidence ≥ this (docs/pipeline.md "Stability").
constexpr float kConfidenceCut = 0.5f;
// An error above this is an outlier (a wrong return, not noise: 4σ of the 10:1 range noise) [m].
constexpr float kOutlierM = 0.30f;

enum class Region : std::uint8_t { edge, sky, bright, dark, normal };
constexpr std::array<Region, 4> kRegions = {Region::sky, Region::bright, Region::dark,
                                            Region::normal};

const char* name(Region r) {
  switch (r) {
    case Region::edge:
      return "edge";
    case Region::sky:
      return "sky";
    case Region::bright:
      return "bright";
    case Region::dark:
      return "dark";
    case Region::normal:
      return "normal";
  }
  return "?";
}

std::uint8_t code(PixelStatus s) {
  return static_cast<std::uint8_t>(s);
}

bool usable(std::uint8_t s) {
  return s == code(PixelStatus::ok) || s == code(PixelStatus::biased) ||
         s == code(PixelStatus::merged_returns);
}

// One capture configuration of the scene's camera.
struct Config {
  std::uint32_t m;
  double base_frequency_hz;
};
constexpr Config kSceneCapture{3, 23e6};  // the scene's (and scene.hpp's default) capture
constexpr Config kFourMoments{4, 20e6};   // for two_dirac (needs m >= 4), 80 MHz

sim::Scene load_scene(const Config& config) {
  sim::Scene scene = sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/stability.yaml");
  sim::CameraSpec& camera = scene.cameras.at(0);
  camera.width = kWidth;
  camera.height = kHeight;
  camera.capture.order = config.m;
  camera.capture.base_frequency_hz = config.base_frequency_hz;
  camera.capture.takes = 1;
  sim::validate_scene(scene);
  return scene;
}

// The table as `tofpipe calibrate` records it: sim/scenes/calibration.yaml's one Dirac per pixel
// seen by the scene's camera (its sensor, fixed pattern, size and capture), N takes averaged.
calibration::CalibrationTable record_table(const sim::Scene& scene) {
  sim::Scene setup = sim::load_scene(TOFPIPE_SOURCE_DIR "/sim/scenes/calibration.yaml");
  setup.cameras.at(0) = scene.cameras.at(0);
  setup.cameras.at(0).pose = {};
  setup.lights.at(0).device = 0;
  setup.render.seed = scene.render.seed;
  sim::validate_scene(setup);
  sim::Simulator simulator(setup, {});
  simulator.prepare();
  auto raw = std::make_unique<msgs::RawFrame>();
  auto truth = std::make_unique<msgs::GroundTruth>();
  calibration::MomentDemodulator demodulator;
  std::vector<calibration::DemodulatedFrame> takes(kCalibrationTakes);
  for (std::uint32_t t = 0; t < kCalibrationTakes; ++t) {
    simulator.frame(kFirstCalibrationFrame + t, *raw, *truth);
    if (t == 0) demodulator.prepare(*raw);
    takes[t].allocate(kWidth, kHeight, demodulator.plan().m);
    if (demodulator.demodulate(*raw, takes[t]) != calibration::DemodulationResult::ok)
      throw std::runtime_error("calibration take " + std::to_string(t) + " does not demodulate");
  }
  calibration::CalibrationTable table = calibration::CalibrationTable::record(
      demodulator.plan(), takes,
      {.calibration_path_m = setup.synthetic_returns.at(0).path_length_m});
  const calibration::TableReport report = table.validate();
  if (!report.ok) throw std::runtime_error("calibration table: " + report.summary());
  return table;
}

// Ground-truth regions, eroded (see the file comment).
std::vector<Region> classify(const msgs::GroundTruth& gt) {
  std::vector<Region> raw_label(kPixels, Region::edge);
  float wall_albedo = 0;  // max of direct · r³ over the wall-distance pixels
  for (std::size_t p = 0; p < kPixels; ++p)
    if (gt.return_count[p] > 0 && gt.range_m[p] > 2.5f)
      wall_albedo =
          std::max(wall_albedo, gt.direct[p] * gt.range_m[p] * gt.range_m[p] * gt.range_m[p]);
  for (std::size_t p = 0; p < kPixels; ++p) {
    const float r = gt.range_m[p];
    if (gt.return_count[p] == 0 || gt.direct[p] <= 0)
      raw_label[p] = Region::sky;
    else if (r < 2.0f)
      raw_label[p] = Region::bright;
    else if (gt.direct[p] * r * r * r < 0.25f * wall_albedo)
      raw_label[p] = Region::dark;
    else
      raw_label[p] = Region::normal;
  }
  std::vector<Region> label(kPixels, Region::edge);
  for (int v = 0; v < int(kHeight); ++v)
    for (int u = 0; u < int(kWidth); ++u) {
      const Region r = raw_label[std::size_t(v) * kWidth + u];
      bool interior = true;
      for (int dv = -kErosionPx; dv <= kErosionPx && interior; ++dv)
        for (int du = -kErosionPx; du <= kErosionPx; ++du) {
          const int uu = std::clamp(u + du, 0, int(kWidth) - 1);
          const int vv = std::clamp(v + dv, 0, int(kHeight) - 1);
          if (raw_label[std::size_t(vv) * kWidth + uu] != r) {
            interior = false;
            break;
          }
        }
      if (interior) label[std::size_t(v) * kWidth + u] = r;
    }
  return label;
}

// Everything one configuration produces before ranging (computed once per test binary).
struct Captured {
  Config config{};
  std::vector<Region> region;
  std::unique_ptr<msgs::GroundTruth> truth = std::make_unique<msgs::GroundTruth>();
  std::unique_ptr<msgs::MomentFrame> moments = std::make_unique<msgs::MomentFrame>();
  calibration::FrameStatistics calibration_statistics;
  std::array<double, 5> snr{};           // per Region
  std::array<std::uint64_t, 5> count{};  // pixels per Region
  std::array<double, 5> b0_snr{};  // per Region: mean of |b_0| / σ(b_0), one take, unsmoothed
  double noise_sigma = 0;          // per complex moment (BatchParams wants σ / √2)
  std::array<double, 5> b0_mean{}, b0_sigma{};  // per Region: mean and temporal σ of b_0 (unbiased)
  // b_0 before biasing over the K takes (no_signal pixels are not smoothed):
  double sky_b0_max = 0;            // the largest of a sky pixel
  double dark_b0_min = 1e30;        // the smallest of a 10:1 pixel
  std::uint64_t raw_saturated = 0;  // pixel·quads clipped in the ranged frame
  std::uint16_t saturation_level = 0;
  std::uint64_t raw_at_max_in_bright = 0, raw_in_bright = 0;  // bucket values in the bright core
};

Captured capture(const Config& config) {
  Captured c;
  c.config = config;
  const sim::Scene scene = load_scene(config);
  calibration::CalibrationTable table = record_table(scene);

  sim::Simulator simulator(scene, {});
  simulator.prepare();
  auto raw = std::make_unique<msgs::RawFrame>();
  simulator.frame(0, *raw, *c.truth, 1'000'000'000);
  c.region = classify(*c.truth);
  for (Region r : c.region) ++c.count[std::size_t(r)];

  calibration::CalibrationConfig cal_config;  // the calibration node's defaults, 1 take
  cal_config.takes = 1;
  // The scene camera's sensor noise model (as the launch / tofpipe evaluate pass it).
  const sim::SensorSpec& sensor = scene.cameras.at(0).sensor;
  cal_config.conversion_gain_e_per_dn = float(sensor.conversion_gain_e_per_dn);
  cal_config.read_noise_electrons = float(sensor.read_noise_electrons);
  cal_config.black_level_dn = float(sensor.black_level_dn);
  {
    // |b_0| / σ(b_0) of the first take per region, as the no-signal test sees them.
    calibration::MomentDemodulator demodulator;
    demodulator.prepare(*raw, {.conversion_gain_e_per_dn = cal_config.conversion_gain_e_per_dn,
                               .read_noise_electrons = cal_config.read_noise_electrons,
                               .black_level_dn = cal_config.black_level_dn});
    calibration::DemodulatedFrame d;
    d.allocate(kWidth, kHeight, demodulator.plan().m);
    if (demodulator.demodulate(*raw, d) != calibration::DemodulationResult::ok)
      throw std::runtime_error("the scene's first take does not demodulate");
    for (std::size_t p = 0; p < kPixels; ++p)
      c.b0_snr[std::size_t(c.region[p])] +=
          std::abs(std::complex<double>(d.re[p], d.im[p])) / std::sqrt(double(d.b0_variance[p]));
    for (std::size_t r = 0; r < 5; ++r)
      if (c.count[r] > 0) c.b0_snr[r] /= double(c.count[r]);
  }
  calibration::CalibrationPipeline cal, unbiased_cal;
  // b_0 as the no_signal test sees it: before biasing (raise_b0 lifts b_0 of most pixels).
  calibration::CalibrationConfig unbiased_config = cal_config;
  unbiased_config.apply_bias = false;
  unbiased_cal.prepare(unbiased_config, table, std::span(raw->quads.data(), raw->quad_count),
                       kWidth, kHeight);
  cal.prepare(cal_config, std::move(table), std::span(raw->quads.data(), raw->quad_count), kWidth,
              kHeight);

  // K single-take frames; the first is the one that is ranged.
  const std::uint32_t m = config.m;
  std::vector<std::complex<double>> sum(kPixels);
  std::vector<double> sum2(kPixels);
  std::vector<double> b0_sum(kPixels), b0_sum2(kPixels);
  std::vector<std::complex<float>> previous(kPixels * m);
  double noise_sum = 0;
  std::uint64_t noise_count = 0;
  auto frame = std::make_unique<msgs::MomentFrame>();
  auto unbiased = std::make_unique<msgs::MomentFrame>();
  for (std::uint32_t k = 0; k < kSnrTakes; ++k) {
    if (k > 0) simulator.frame(k, *raw, *c.truth, 1'000'000'000 + k * 33'333'333ull);
    if (k == 0) {
      c.saturation_level = std::uint16_t(raw->saturation_level);
      c.raw_saturated = simulator.last_exposure().saturated_pixels;
      for (std::size_t p = 0; p < kPixels; ++p) {
        if (c.region[p] != Region::bright) continue;
        for (std::uint32_t q = 0; q < raw->quad_count; ++q) {
          ++c.raw_in_bright;
          c.raw_at_max_in_bright += raw->quad_images[q * kPixels + p] >= raw->saturation_level;
        }
      }
    }
    if (cal.push(*raw, *frame) != calibration::PushResult::frame_ready ||
        unbiased_cal.push(*raw, *unbiased) != calibration::PushResult::frame_ready)
      throw std::runtime_error("calibration did not return a frame for take " + std::to_string(k));
    if (k == 0) {
      *c.moments = *frame;
      c.calibration_statistics = cal.last_statistics();
    }
    for (std::size_t p = 0; p < kPixels; ++p) {
      const std::complex<double> b1(frame->moments_re[kPixels + p], frame->moments_im[kPixels + p]);
      sum[p] += b1;
      sum2[p] += std::norm(b1);
      const double b0 = unbiased->moments_re[p];
      b0_sum[p] += b0;
      b0_sum2[p] += b0 * b0;
      if (c.region[p] == Region::sky) c.sky_b0_max = std::max(c.sky_b0_max, b0);
      if (c.region[p] == Region::dark) c.dark_b0_min = std::min(c.dark_b0_min, b0);
      // Noise σ as range/src/evaluation.cpp measures it: consecutive frames of a static scene
      // differ by n₁ − n₂, E|n₁ − n₂|² = 2σ²; over the usable scene pixels and j = 1..m.
      for (std::uint32_t j = 1; j <= m; ++j) {
        const std::complex<float> b(frame->moments_re[j * kPixels + p],
                                    frame->moments_im[j * kPixels + p]);
        std::complex<float>& before = previous[(j - 1) * kPixels + p];
        if (k > 0 && c.truth->return_count[p] > 0 && usable(frame->status[p])) {
          noise_sum += std::norm(b - before);
          ++noise_count;
        }
        before = b;
      }
    }
  }
  c.noise_sigma = noise_count == 0 ? 1e-2 : std::sqrt(noise_sum / (2.0 * double(noise_count)));

  // Region SNR = mean |b̄| / sqrt(mean σ²).
  std::array<double, 5> mean_abs{}, mean_var{};
  for (std::size_t p = 0; p < kPixels; ++p) {
    const std::size_t r = std::size_t(c.region[p]);
    const std::complex<double> mean = sum[p] / double(kSnrTakes);
    const double var = (sum2[p] - double(kSnrTakes) * std::norm(mean)) / double(kSnrTakes - 1);
    mean_abs[r] += std::abs(mean);
    mean_var[r] += std::max(var, 0.0);
    const double b0 = b0_sum[p] / double(kSnrTakes);
    c.b0_mean[r] += b0;
    c.b0_sigma[r] += std::max(0.0, (b0_sum2[p] - double(kSnrTakes) * b0 * b0) / (kSnrTakes - 1));
  }
  for (std::size_t r = 0; r < 5; ++r) {
    const double pixels = double(std::max<std::uint64_t>(c.count[r], 1));
    c.snr[r] = mean_var[r] > 0 ? (mean_abs[r] / pixels) / std::sqrt(mean_var[r] / pixels) : 0.0;
    c.b0_mean[r] /= pixels;
    c.b0_sigma[r] = std::sqrt(c.b0_sigma[r] / pixels);
  }
  return c;
}

const Captured& captured(const Config& config) {
  static std::map<std::uint32_t, Captured> cache;  // by m (the two configurations differ in m)
  auto it = cache.find(config.m);
  if (it == cache.end()) it = cache.emplace(config.m, capture(config)).first;
  return it->second;
}

// ---- finiteness --------------------------------------------------------------------------------

std::size_t non_finite(std::span<const float> values) {
  return std::size_t(
      std::count_if(values.begin(), values.end(), [](float v) { return !std::isfinite(v); }));
}

template <typename Array>
std::span<const float> plane(const Array& a, std::size_t first, std::size_t count) {
  return {a.data() + first, count};
}

// Per region: status counts and, where the range is usable, errors and confidences.
struct RegionResult {
  std::array<std::uint32_t, 11> status{};
  std::uint32_t pixels = 0, valid = 0, cloud_valid = 0;
  std::vector<float> errors, confidence;
  std::vector<float> outlier_confidence;  // of the valid pixels with error > kOutlierM
  // Valid pixels with confidence ≥ kConfidenceCut (what a consumer that filters keeps), and those
  // of them with an error > kOutlierM.
  std::uint32_t confident = 0, confident_outliers = 0;
  double median_error() const {
    if (errors.empty()) return 0;
    std::vector<float> e = errors;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    return e[e.size() / 2];
  }
  double quantile_error(double q) const {
    if (errors.empty()) return 0;
    std::vector<float> e = errors;
    const std::size_t k = std::min(e.size() - 1, std::size_t(q * double(e.size())));
    std::nth_element(e.begin(), e.begin() + k, e.end());
    return e[k];
  }
  double mean_confidence() const {
    double s = 0;
    for (float v : confidence) s += v;
    return confidence.empty() ? 0.0 : s / double(confidence.size());
  }
  double share(PixelStatus s) const { return pixels ? double(status[code(s)]) / pixels : 0.0; }
  double valid_share() const { return pixels ? double(valid) / pixels : 0.0; }
  double outlier_share() const {
    return errors.empty() ? 0.0 : double(outlier_confidence.size()) / double(errors.size());
  }
  double confident_share() const { return valid ? double(confident) / double(valid) : 0.0; }
  double confident_outlier_share() const {
    return confident == 0 ? 0.0 : double(confident_outliers) / double(confident);
  }
  double mean_outlier_confidence() const {
    double s = 0;
    for (float v : outlier_confidence) s += v;
    return outlier_confidence.empty() ? 0.0 : s / double(outlier_confidence.size());
  }
};

std::string status_summary(const RegionResult& r) {
  std::string text;
  for (std::size_t s = 0; s < r.status.size(); ++s) {
    if (r.status[s] == 0) continue;
    text += std::string(text.empty() ? "" : ", ") +
            std::string(tofpipe::core::to_string(PixelStatus(s))) + " " +
            std::to_string(r.status[s]);
  }
  return text;
}

fs::path output_dir() {
  const fs::path dir = fs::temp_directory_path() /
                       ("tofpipe_stability_" + std::to_string(static_cast<long>(::getpid())));
  fs::create_directories(dir);
  return dir;
}

// Every FLOAT32 field of every point of a PCD / PLY read back by PCL: count of non-finite values.
std::size_t non_finite_fields(const pcl::PCLPointCloud2& cloud) {
  std::size_t bad = 0;
  const std::size_t points = std::size_t(cloud.width) * cloud.height;
  for (const auto& field : cloud.fields) {
    if (field.datatype != pcl::PCLPointField::FLOAT32) continue;
    for (std::size_t i = 0; i < points; ++i) {
      float v;
      std::memcpy(&v, cloud.data.data() + i * cloud.point_step + field.offset, sizeof v);
      bad += !std::isfinite(v);
    }
  }
  return bad;
}

float field(const pcl::PCLPointCloud2& cloud, std::size_t index, const std::string& name) {
  for (const auto& f : cloud.fields)
    if (f.name == name) {
      float v;
      std::memcpy(&v, cloud.data.data() + index * cloud.point_step + f.offset, sizeof v);
      return v;
    }
  ADD_FAILURE() << "no field " << name;
  return 0;
}

// A PCD / PLY read back by PCL: organised full size, no non-finite field, the sign's pixels at
// the origin with confidence 0.
void check_cloud_file(const Captured& c, const std::string& path) {
  SCOPED_TRACE(path);
  pcl::PCLPointCloud2 file;
  const bool pcd = path.ends_with(".pcd");
  ASSERT_EQ(pcd ? pcl::io::loadPCDFile(path, file) : pcl::io::loadPLYFile(path, file), 0);
  ASSERT_EQ(std::size_t(file.width) * file.height, kPixels);
  EXPECT_EQ(non_finite_fields(file), 0U);
  std::uint32_t bright_nonzero = 0;
  for (std::size_t p = 0; p < kPixels; ++p)
    if (c.region[p] == Region::bright)
      bright_nonzero += field(file, p, "x") != 0 || field(file, p, "y") != 0 ||
                        field(file, p, "z") != 0 || field(file, p, "confidence") != 0;
  EXPECT_EQ(bright_nonzero, 0U);
}

// Runs one method on the captured frame, checks everything, writes and reads back the files.
// Returns the per-region results (for the summary and the region assertions).
std::array<RegionResult, 5> run_method(const Captured& c, const msgs::MomentFrame& moments,
                                       Method method, const std::string& tag, const fs::path& dir) {
  SCOPED_TRACE(std::string(tofpipe::core::to_string(method)) + " " + tag);
  const std::uint32_t m = c.config.m;
  const double f = c.config.base_frequency_hz;
  range::RangeConfig config;
  config.method = method;
  config.threads = 2;
  config.intrinsics = range::intrinsics_from_fov(kWidth, kHeight, 74.0);
  config.compute_confidence = true;
  config.compute_range_interval = true;  // every plane of the RangeFrame exercised
  config.solver.noise_sigma = c.noise_sigma / std::numbers::sqrt2;
  range::RangePipeline pipeline;
  pipeline.prepare(config, kWidth, kHeight, m, f);

  auto out = std::make_unique<msgs::RangeFrame>();
  auto cloud = std::make_unique<msgs::PointCloud>();
  EXPECT_TRUE(pipeline.process(moments, *out, cloud.get()));

  // No NaN / Inf in any float plane of the MomentFrame, RangeFrame and PointCloud.
  for (std::uint32_t j = 0; j <= m; ++j) {
    EXPECT_EQ(non_finite(plane(moments.moments_re, j * kPixels, kPixels)), 0U) << "re b" << j;
    EXPECT_EQ(non_finite(plane(moments.moments_im, j * kPixels, kPixels)), 0U) << "im b" << j;
  }
  EXPECT_EQ(non_finite(plane(out->range_m, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->amplitude, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->direct, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->indirect, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->confidence, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->range_lower_m, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->range_upper_m, 0, kPixels)), 0U);
  const std::size_t planes = out->max_returns;
  EXPECT_EQ(non_finite(plane(out->returns_range_m, 0, planes * kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(out->returns_weight, 0, planes * kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(cloud->x, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(cloud->y, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(cloud->z, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(cloud->intensity, 0, kPixels)), 0U);
  EXPECT_EQ(non_finite(plane(cloud->confidence, 0, kPixels)), 0U);

  std::array<RegionResult, 5> result;
  std::uint32_t bad_confidence = 0, bad_invalid_point = 0, bad_valid_flag = 0, bad_range = 0;
  for (std::size_t p = 0; p < kPixels; ++p) {
    const std::uint8_t s = out->status[p];
    const float conf = out->confidence[p];
    bad_confidence += !(conf >= 0.0f && conf <= 1.0f);
    bad_range += !(out->range_m[p] >= 0.0f && out->range_m[p] < out->unambiguous_range_m);
    const bool valid = usable(s) && out->return_count[p] > 0;
    bad_valid_flag += cloud->valid[p] != (valid ? 1 : 0);
    if (!cloud->valid[p])
      bad_invalid_point +=
          cloud->x[p] != 0 || cloud->y[p] != 0 || cloud->z[p] != 0 || cloud->confidence[p] != 0;
    RegionResult& r = result[std::size_t(c.region[p])];
    ++r.pixels;
    ++r.status[std::min<std::size_t>(s, 10)];
    r.cloud_valid += cloud->valid[p];
    if (valid) {
      ++r.valid;
      r.confidence.push_back(conf);
      r.confident += conf >= kConfidenceCut;
      if (c.truth->return_count[p] > 0) {
        const float e = std::abs(out->range_m[p] - c.truth->range_m[p]);
        r.errors.push_back(e);
        if (e > kOutlierM) r.outlier_confidence.push_back(conf);
        r.confident_outliers += conf >= kConfidenceCut && e > kOutlierM;
      }
    }
  }
  EXPECT_EQ(bad_confidence, 0U) << "confidence outside [0, 1]";
  EXPECT_EQ(bad_range, 0U) << "range outside [0, c/2f)";
  EXPECT_EQ(bad_valid_flag, 0U) << "PointCloud.valid differs from the RangeFrame status";
  EXPECT_EQ(bad_invalid_point, 0U) << "an invalid point is not (0, 0, 0) with confidence 0";

  // ---- the files: every format, every pixel (decimation 1), read back ----
  const std::string camera = std::string(tofpipe::core::to_string(method)) + "_" + tag;
  outputs::FileWriterOptions options;
  options.out_dir = dir.string();
  options.camera = camera;
  options.formats = outputs::parse_output_formats("exr,png,pcd,ply");
  options.every_n = 1;
  options.decimation = 1;
  std::uint64_t sequence = 0;
  {
    outputs::FrameFileWriter writer(options);
    writer.offer_range(*out);
    writer.offer_cloud(*cloud);
    writer.flush();
    const outputs::FileWriterCounters counters = writer.counters();
    EXPECT_EQ(counters.frames_written, 1U);
    EXPECT_EQ(counters.files_written, 5U);
    EXPECT_EQ(counters.write_errors + counters.rejected + counters.clouds_missing, 0U);
    sequence = out->header.sequence;
    for (const std::string& path : writer.file_paths(sequence))
      EXPECT_TRUE(fs::exists(path)) << path;
  }
  const std::string stem = (dir / camera).string() + "_" + [&] {
    char digits[32];
    std::snprintf(digits, sizeof digits, "%06llu", static_cast<unsigned long long>(sequence));
    return std::string(digits);
  }();

  const sim::ExrImage exr = sim::read_exr(stem + "_depth.exr");
  EXPECT_EQ(exr.width, kWidth);
  EXPECT_EQ(exr.height, kHeight);
  for (const auto& [channel, values] : exr.channels)
    EXPECT_EQ(non_finite(values), 0U) << "EXR channel " << channel;
  const std::vector<float>& exr_status = exr.channel("status", stem);
  const std::vector<float>& exr_range = exr.channel("range", stem);
  std::uint32_t status_mismatch = 0, range_mismatch = 0;
  for (std::size_t p = 0; p < kPixels; ++p) {
    status_mismatch += exr_status[p] != float(out->status[p]);
    range_mismatch += exr_range[p] != out->range_m[p];
  }
  EXPECT_EQ(status_mismatch, 0U) << "EXR status channel differs from the RangeFrame";
  EXPECT_EQ(range_mismatch, 0U) << "EXR range channel differs from the RangeFrame";

  for (const char* suffix : {"_points.pcd", "_points.ply"}) check_cloud_file(c, stem + suffix);
  return result;
}

void print(Method method, const std::string& tag, const std::array<RegionResult, 5>& result) {
  for (Region region : kRegions) {
    const RegionResult& r = result[std::size_t(region)];
    std::printf(
        "  %-13s %-8s %-6s %5u px  valid %5.1f %%  median %5.2f cm  p90 %6.2f cm  >30cm %5.1f %% "
        "(conf %.3f)  conf %.3f  conf>=%.1f: %5.1f %% kept, >30cm %4.1f %%  [%s]\n",
        std::string(tofpipe::core::to_string(method)).c_str(), tag.c_str(), name(region), r.pixels,
        100 * r.valid_share(), 100 * r.median_error(), 100 * r.quantile_error(0.9),
        100 * r.outlier_share(), r.mean_outlier_confidence(), r.mean_confidence(),
        double(kConfidenceCut), 100 * r.confident_share(), 100 * r.confident_outlier_share(),
        status_summary(r).c_str());
  }
}

std::vector<Method> methods_for(std::uint32_t m) {
  std::vector<Method> list = {Method::naive, Method::two_frequency, Method::mese, Method::pisarenko,
                              Method::adaptive};
  if (m >= 4) list.insert(list.begin() + 2, Method::two_dirac);
  return list;
}

// ---- the regions and the SNR -------------------------------------------------------------------

TEST(Stability, SceneHasAllFourRegionsAndTheDarkPatchIsAt10To1) {
  const Captured& c = captured(kSceneCapture);
  std::printf("regions at %ux%u (2 px erosion):", kWidth, kHeight);
  for (Region r : kRegions)
    std::printf(" %s %llu px", name(r), static_cast<unsigned long long>(c.count[std::size_t(r)]));
  std::printf(
      "\nSNR |b1|/sigma(b1), one calibrated take: dark %.2f, normal %.2f; noise sigma "
      "%.4g per complex moment\n",
      c.snr[std::size_t(Region::dark)], c.snr[std::size_t(Region::normal)], c.noise_sigma);
  for (Region r : kRegions)
    std::printf("  %-6s b0 mean %8.3f  temporal sigma %7.3f  |b0|/sigma(b0) one take %6.2f\n",
                name(r), c.b0_mean[std::size_t(r)], c.b0_sigma[std::size_t(r)],
                c.b0_snr[std::size_t(r)]);
  std::printf("  b0 before biasing over %u takes: sky max %.3f, dark min %.3f\n", kSnrTakes,
              c.sky_b0_max, c.dark_b0_min);
  for (Region r : kRegions) EXPECT_GE(c.count[std::size_t(r)], 200U) << name(r);
  EXPECT_NEAR(c.snr[std::size_t(Region::dark)], 10.0, 2.0);
  EXPECT_GT(c.snr[std::size_t(Region::normal)], 3.0 * c.snr[std::size_t(Region::dark)]);
}

TEST(Stability, TheBrightSignClipsRawBucketsAndIsSaturatedInTheMomentFrame) {
  const Captured& c = captured(kSceneCapture);
  std::printf(
      "raw: %llu of %llu bright-core bucket values at the ADC maximum %u DN; %llu "
      "pixel-quads clipped in the frame\n",
      static_cast<unsigned long long>(c.raw_at_max_in_bright),
      static_cast<unsigned long long>(c.raw_in_bright), c.saturation_level,
      static_cast<unsigned long long>(c.raw_saturated));
  EXPECT_GT(c.raw_at_max_in_bright, 0U);
  std::uint32_t bright = 0, saturated = 0, saturated_elsewhere = 0;
  for (std::size_t p = 0; p < kPixels; ++p) {
    const bool sat = c.moments->status[p] == code(PixelStatus::saturated);
    if (c.region[p] == Region::bright) {
      ++bright;
      saturated += sat;
    } else if (c.region[p] != Region::edge) {
      saturated_elsewhere += sat;
    }
  }
  EXPECT_EQ(saturated, bright) << "every pixel of the sign's core is saturated";
  EXPECT_EQ(saturated_elsewhere, 0U) << "nothing but the sign saturates";
}

// Zero signal in the MomentFrame, with the calibration's default settings: every sky pixel is
// flagged no_signal (|b_0| < 5·σ(b_0), docs/calibration.md "No signal"), and the 10:1 patch is
// not: at most kDarkNoSignalShare of it (its b_0 is at SNR ≈ 7, see the regions test's print).
TEST(Stability, ZeroSignalIsFlaggedInTheMomentFrameWithTheDefaultSettings) {
  const Captured& c = captured(kSceneCapture);
  std::array<std::uint32_t, 11> sky_status{}, dark_status{};
  for (std::size_t p = 0; p < kPixels; ++p) {
    if (c.region[p] == Region::sky)
      ++sky_status[std::min<std::size_t>(c.moments->status[p], 10)];
    else if (c.region[p] == Region::dark)
      ++dark_status[std::min<std::size_t>(c.moments->status[p], 10)];
  }
  const std::uint64_t sky = c.count[std::size_t(Region::sky)];
  const std::uint64_t dark = c.count[std::size_t(Region::dark)];
  std::printf(
      "moment frame, default settings: sky %llu px: no_signal %u, ok %u, biased %u; dark %llu px: "
      "no_signal %u\n",
      static_cast<unsigned long long>(sky), sky_status[code(PixelStatus::no_signal)],
      sky_status[code(PixelStatus::ok)], sky_status[code(PixelStatus::biased)],
      static_cast<unsigned long long>(dark), dark_status[code(PixelStatus::no_signal)]);
  EXPECT_EQ(sky_status[code(PixelStatus::no_signal)], sky);
  EXPECT_LE(double(dark_status[code(PixelStatus::no_signal)]), kDarkNoSignalShare * double(dark));
  // |b_0| / σ(b_0): noise in the sky (Rayleigh mean √(π/2) ≈ 1.25), well above 5 on the patch.
  EXPECT_LT(c.b0_snr[std::size_t(Region::sky)], 2.0);
  EXPECT_GT(c.b0_snr[std::size_t(Region::dark)], 6.0);
}

// ---- every method ------------------------------------------------------------------------------

// What holds for every method on any calibrated frame: (b), (c) and (a).
void check_measured_regions(Method method, const std::array<RegionResult, 5>& result) {
  const RegionResult& bright = result[std::size_t(Region::bright)];
  const RegionResult& dark = result[std::size_t(Region::dark)];
  const RegionResult& normal = result[std::size_t(Region::normal)];
  // (b) saturated: flagged with the reason, no point.
  EXPECT_EQ(bright.status[code(PixelStatus::saturated)], bright.pixels) << status_summary(bright);
  EXPECT_EQ(bright.cloud_valid, 0U);
  // (c) normal wall: ranged, small error.
  EXPECT_GE(normal.valid_share(), 0.99) << status_summary(normal);
  EXPECT_LT(normal.median_error(), 0.02);
  // (a) 10:1: ranged, bounded median error, lower confidence than the wall.
  EXPECT_GE(dark.valid_share(), 0.9) << status_summary(dark);
  EXPECT_LT(dark.median_error(), 0.10);
  EXPECT_LT(dark.mean_confidence(), normal.mean_confidence());
  // Its wrong returns (> 30 cm) carry low confidence: among the pixels a consumer keeps at
  // confidence ≥ 0.5, fewer than 5 % are wrong.
  EXPECT_LT(dark.confident_outlier_share(), 0.05);
  // Before any filtering, wrong returns stay rare — except Pisarenko's first return, which at
  // 10:1 is a noise return in front of the wall for ≈ 21 % of the pixels (reported in
  // docs/pipeline.md "Stability"; the confidence cut above is what holds for it).
  if (method != Method::pisarenko) {
    EXPECT_LT(dark.outlier_share(), 0.10);
  }
}

// (d) zero signal: no range; flagged no_signal (or no_return).
void check_sky_flagged(const std::array<RegionResult, 5>& result) {
  const RegionResult& sky = result[std::size_t(Region::sky)];
  EXPECT_EQ(sky.valid, 0U) << status_summary(sky);
  EXPECT_EQ(sky.status[code(PixelStatus::no_signal)] + sky.status[code(PixelStatus::no_return)],
            sky.pixels)
      << status_summary(sky);
}

class StabilityMethods : public ::testing::TestWithParam<Config> {};

TEST_P(StabilityMethods, EveryMethodFlagsSaturationAndZeroSignalAndWritesNoNaN) {
  const Captured& c = captured(GetParam());
  const fs::path dir = output_dir();
  const std::string m = c.config.m == 3 ? "m3" : "m4";
  for (Method method : methods_for(c.config.m)) {
    SCOPED_TRACE(std::string(tofpipe::core::to_string(method)) + " " + m);
    // The calibration node's defaults.
    const auto plain = run_method(c, *c.moments, method, m, dir);
    print(method, m, plain);
    check_measured_regions(method, plain);
    check_sky_flagged(plain);  // the calibration's no-signal test (docs/calibration.md)
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Captures, StabilityMethods, ::testing::Values(kSceneCapture, kFourMoments),
                         [](const ::testing::TestParamInfo<Config>& info) {
                           return info.param.m == 3 ? std::string("m3") : std::string("m4");
                         });

TEST(Stability, TwoDiracRefusesThreeMomentsWithAClearMessage) {
  range::RangeConfig config;
  config.method = Method::two_dirac;
  config.intrinsics = range::intrinsics_from_fov(kWidth, kHeight, 74.0);
  range::RangePipeline pipeline;
  try {
    pipeline.prepare(config, kWidth, kHeight, 3, 23e6);
    ADD_FAILURE() << "two_dirac at m = 3 was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("two_dirac"), std::string::npos) << what;
    EXPECT_NE(what.find("m = 3"), std::string::npos) << what;
  }
}

}  // namespace
