// The per-pixel calibration table (seed 000 Sec. 4.2): recorded from a Dirac at a known path
// L_cal through synthetic per-pixel complex gains it equals the gains normalised to b_0 = 1 (the
// L_cal phase divided out); validate() finds NaN and dead pixels; the EXR file round-trips and
// every bad file gives an error naming the file, the channel / attribute and the value.
#include "tofpipe/calibration/calibration_table.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "synthetic_buckets.hpp"
#include "tofpipe/calibration/calibration_table_io.hpp"

namespace tofpipe::calibration {
namespace {

using ::testing::AllOf;
using testing::Cd;
using ::testing::HasSubstr;

constexpr std::uint32_t kW = 12, kH = 8;
constexpr double kPathM = 0.6;  // the calibration Dirac [m]

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "tofpipe_calibration_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

struct Recorded {
  testing::SyntheticScene scene{kW, kH};
  MomentPlan plan;
  CalibrationTable table;
  RecordSummary summary;
};

// The calibration setup: every pixel sees one Dirac of weight 20000 DN at kPathM.
Recorded record(ZerothMoment zeroth, std::uint32_t m = 3, std::uint32_t takes = 3,
                void (*edit)(testing::SyntheticScene&) = nullptr) {
  Recorded r;
  r.scene.random_gains(42);
  for (std::size_t p = 0; p < r.scene.pixels(); ++p) {
    r.scene.returns[p] = {{kPathM, 20000.0}};
    r.scene.ambient[p] = 20000.0;
  }
  if (edit) edit(r.scene);
  const auto quads = testing::make_plan(m, 20e6, zeroth);
  r.plan = analyse_plan(quads, kW, kH);
  MomentDemodulator demodulator;
  demodulator.prepare(quads, kW, kH);
  std::vector<DemodulatedFrame> frames(takes);
  auto raw = testing::make_raw();
  testing::render(r.scene, quads, *raw);
  for (auto& f : frames) {
    f.allocate(kW, kH, m);
    EXPECT_EQ(demodulator.demodulate(*raw, f), DemodulationResult::ok);
  }
  r.table = CalibrationTable::record(r.plan, frames, {.calibration_path_m = kPathM}, &r.summary);
  return r;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CalibrationTable, RecordedFactorsAreTheGainsNormalisedToB0) {
  for (auto zeroth :
       {ZerothMoment::unmodulated, ZerothMoment::low_frequency, ZerothMoment::estimated}) {
    const Recorded r = record(zeroth);
    EXPECT_TRUE(r.table.validate().ok) << r.table.validate().summary();
    EXPECT_EQ(r.table.takes, 3u);
    EXPECT_EQ(r.table.zeroth, zeroth);
    EXPECT_DOUBLE_EQ(r.table.calibration_path_m, kPathM);
    const std::size_t n = r.scene.pixels();
    for (std::size_t p = 0; p < n; ++p) {
      const auto& g = r.scene.gain[p];
      // Sec. 4.2: c_j = r_j·e^{−ijφ(L_cal)} / |r_ref| = g_j / |g_ref| (the Dirac's weight cancels).
      const double ref = zeroth == ZerothMoment::estimated ? std::abs(g[1]) : std::abs(g[0]);
      for (std::uint32_t j = 1; j <= 3; ++j) {
        const Cd expected = g[j] / ref;
        EXPECT_NEAR(r.table.c_re[j * n + p], expected.real(), 2e-4) << "j " << j << " p " << p;
        EXPECT_NEAR(r.table.c_im[j * n + p], expected.imag(), 2e-4) << "j " << j << " p " << p;
      }
      const Cd c0 = zeroth == ZerothMoment::low_frequency ? g[0] / std::abs(g[0]) : Cd(1.0);
      EXPECT_NEAR(r.table.c_re[p], c0.real(), 2e-4);
      EXPECT_NEAR(r.table.c_im[p], c0.imag(), 2e-4);
    }
  }
}

TEST(CalibrationTable, ValidateReportsDarkSaturatedWeakAndNonFinitePixels) {
  Recorded r = record(ZerothMoment::unmodulated, 3, 3, [](testing::SyntheticScene& s) {
    s.returns[5] = {};              // no light: dark
    s.ambient[17] = 60000.0;        // over the ADC: saturated
    s.gain[30][2] = Cd(0.02, 0.0);  // harmonic 2 hardly modulated there
  });
  EXPECT_EQ(r.summary.dark_pixels, 1u);
  EXPECT_EQ(r.summary.saturated_pixels, 1u);
  r.table.c_re[1 * kW * kH + 40] = std::numeric_limits<float>::quiet_NaN();
  const TableReport report = r.table.validate();
  EXPECT_FALSE(report.ok);
  EXPECT_EQ(report.dead_pixels, 4u);
  EXPECT_EQ(report.non_finite_values, 1u);
  const std::string text = report.summary();
  EXPECT_THAT(text, HasSubstr("pixel (5, 0): c0 = 0: no calibration signal"));
  EXPECT_THAT(text, HasSubstr("pixel (5, 1): c0 = 0"));        // pixel 17
  EXPECT_THAT(text, HasSubstr("pixel (6, 2): |c2| = 0.02"));   // pixel 30
  EXPECT_THAT(text, HasSubstr("pixel (4, 3): c1.re is nan"));  // pixel 40
  EXPECT_THAT(text, HasSubstr("REJECTED"));
}

TEST(CalibrationTableFile, ExrRoundTripKeepsEveryValueAndField) {
  const Recorded r = record(ZerothMoment::low_frequency, 4);
  const std::string path = temp_path("round_trip.exr");
  write_calibration_table(r.table, path);
  const CalibrationTable back = load_calibration_table(path, kW, kH);
  EXPECT_EQ(back.source, path);
  EXPECT_EQ(back.width, kW);
  EXPECT_EQ(back.height, kH);
  EXPECT_EQ(back.m, 4u);
  EXPECT_EQ(back.zeroth, ZerothMoment::low_frequency);
  EXPECT_EQ(back.base_frequency_hz, r.table.base_frequency_hz);
  EXPECT_EQ(back.zeroth_frequency_hz, 0.9e6);
  EXPECT_EQ(back.calibration_path_m, kPathM);
  EXPECT_EQ(back.takes, 3u);
  EXPECT_EQ(back.phase_scheme, 2u);
  EXPECT_EQ(back.phase_steps, 8u);
  EXPECT_EQ(back.c_re, r.table.c_re);  // FLOAT channels: bit-exact
  EXPECT_EQ(back.c_im, r.table.c_im);
}

// A hand-made EXR with the given channels and the standard attributes (some overridable).
void write_exr(const std::string& path, int w, int h, const std::vector<std::string>& channels,
               float value, const std::string& zeroth = "unmodulated", bool with_m = true) {
  Imf::Header header(w, h);
  header.insert("tofpipe.format_version", Imf::IntAttribute(1));
  if (with_m) header.insert("tofpipe.m", Imf::IntAttribute(1));
  header.insert("tofpipe.base_frequency_hz", Imf::DoubleAttribute(20e6));
  header.insert("tofpipe.zeroth_moment", Imf::StringAttribute(zeroth));
  header.insert("tofpipe.zeroth_frequency_hz", Imf::DoubleAttribute(0));
  header.insert("tofpipe.calibration_path_m", Imf::DoubleAttribute(0.5));
  header.insert("tofpipe.takes", Imf::IntAttribute(4));
  header.insert("tofpipe.phase_scheme", Imf::IntAttribute(2));
  header.insert("tofpipe.phase_steps", Imf::IntAttribute(8));
  std::vector<std::vector<float>> planes(channels.size(),
                                         std::vector<float>(std::size_t(w) * h, value));
  Imf::FrameBuffer frame;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    header.channels().insert(channels[c], Imf::Channel(Imf::FLOAT));
    if (channels[c] == "c0.re") std::fill(planes[c].begin(), planes[c].end(), 1.0f);
    if (channels[c] == "c0.im") std::fill(planes[c].begin(), planes[c].end(), 0.0f);
    frame.insert(channels[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data()),
                                         sizeof(float), sizeof(float) * w));
  }
  Imf::OutputFile file(path.c_str(), header);
  file.setFrameBuffer(frame);
  file.writePixels(h);
}

TEST(CalibrationTableFile, BadFilesGiveClearErrors) {
  const std::vector<std::string> all{"c0.re", "c0.im", "c1.re", "c1.im"};
  const std::string ok = temp_path("ok.exr");
  write_exr(ok, 4, 3, all, 0.9f);
  EXPECT_NO_THROW(load_calibration_table(ok, 4, 3));

  // Missing channel.
  const std::string missing = temp_path("missing_channel.exr");
  write_exr(missing, 4, 3, {"c0.re", "c0.im", "c1.re"}, 0.9f);
  EXPECT_THAT(error_of([&] { read_calibration_table(missing); }),
              AllOf(HasSubstr("calibration table '" + missing + "'"),
                    HasSubstr("channel 'c1.im' is missing")));
  // NaN values.
  const std::string nan = temp_path("nan.exr");
  write_exr(nan, 4, 3, all, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(error_of([&] { load_calibration_table(nan, 4, 3); }),
              AllOf(HasSubstr(nan), HasSubstr("24 non-finite values"),
                    HasSubstr("pixel (0, 0): c1.re is nan"), HasSubstr("REJECTED")));
  // Wrong size for the sensor.
  const std::string small = temp_path("small.exr");
  write_exr(small, 320, 240, all, 0.9f);
  EXPECT_THAT(error_of([&] { load_calibration_table(small, 640, 480); }),
              AllOf(HasSubstr(small), HasSubstr("table is 320×240, sensor is 640×480")));
  // Dead pixels (no modulation: |c1| = 0).
  const std::string dead = temp_path("dead.exr");
  write_exr(dead, 4, 3, all, 0.0f);
  EXPECT_THAT(error_of([&] { load_calibration_table(dead, 4, 3); }),
              AllOf(HasSubstr(dead), HasSubstr("12 dead"), HasSubstr("|c1| = 0")));
  // Missing / wrong attributes.
  const std::string no_m = temp_path("no_m.exr");
  write_exr(no_m, 4, 3, all, 0.9f, "unmodulated", false);
  EXPECT_THAT(error_of([&] { read_calibration_table(no_m); }),
              AllOf(HasSubstr(no_m), HasSubstr("attribute 'tofpipe.m' is missing")));
  const std::string mode = temp_path("mode.exr");
  write_exr(mode, 4, 3, all, 0.9f, "sometimes");
  EXPECT_THAT(error_of([&] { read_calibration_table(mode); }),
              AllOf(HasSubstr(mode), HasSubstr("'tofpipe.zeroth_moment' is 'sometimes'")));
  // Not there / not an EXR.
  const std::string absent = temp_path("absent.exr");
  std::filesystem::remove(absent);
  EXPECT_THAT(error_of([&] { read_calibration_table(absent); }), HasSubstr(absent));
  const std::string text = temp_path("text.exr");
  std::ofstream(text) << "not an image\n";
  EXPECT_THAT(error_of([&] { read_calibration_table(text); }),
              HasSubstr("calibration table '" + text + "'"));
}

TEST(CalibrationTable, IncompatiblePlansAreNamed) {
  const Recorded r = record(ZerothMoment::unmodulated, 2);
  EXPECT_NO_THROW(r.table.check_compatible(r.plan, false));
  EXPECT_THAT(error_of([&] {
                r.table.check_compatible(
                    analyse_plan(testing::make_plan(2, 20e6, ZerothMoment::unmodulated), 24, 8),
                    false);
              }),
              HasSubstr("calibration table is 12×8, sensor is 24×8"));
  EXPECT_THAT(error_of([&] {
                r.table.check_compatible(
                    analyse_plan(testing::make_plan(3, 20e6, ZerothMoment::unmodulated), kW, kH),
                    false);
              }),
              HasSubstr("m = 2 but the capture plan measures m = 3"));
  EXPECT_THAT(error_of([&] {
                r.table.check_compatible(
                    analyse_plan(testing::make_plan(2, 21e6, ZerothMoment::unmodulated), kW, kH),
                    false);
              }),
              HasSubstr("base_frequency_hz = 20000000 but the capture plan's harmonic 1 is at "
                        "21000000 Hz"));
  const auto low = analyse_plan(testing::make_plan(2, 20e6, ZerothMoment::low_frequency), kW, kH);
  EXPECT_THAT(error_of([&] { r.table.check_compatible(low, false); }),
              HasSubstr("zeroth_moment = unmodulated but the capture plan measures b0 as "
                        "low_frequency"));
  EXPECT_NO_THROW(r.table.check_compatible(low, true));  // b0 estimated: any table
}

TEST(CalibrationTable, RecordRejectsBadInput) {
  const Recorded r = record(ZerothMoment::unmodulated, 2);
  std::vector<DemodulatedFrame> wrong(1);
  wrong[0].allocate(kW, kH, 3);
  EXPECT_THAT(error_of([&] { CalibrationTable::record(r.plan, wrong, {}); }),
              HasSubstr("take 0 is 12×8 with m = 3, the plan is 12×8 with m = 2"));
  EXPECT_THAT(error_of([&] { CalibrationTable::record(r.plan, {}, {}); }),
              HasSubstr("0 takes given"));
}

}  // namespace
}  // namespace tofpipe::calibration
