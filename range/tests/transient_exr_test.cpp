// The transient image on request: MESE density / cumulative mass per time bin as EXR channels.
// Known answers: one Dirac at range d (+ a little uniform) peaks in the bin of d (seed 000 Eq. 2,
// the MESE of a nearly sparse pixel is a sharp peak at the Dirac); the cumulative mass reaches
// b₀ at the last bin (Theorem 1: the MESE reproduces b₀).
#include <gtest/gtest.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/range/transient_exr.hpp"

namespace tofpipe::range {
namespace {

constexpr std::uint32_t kW = 8, kH = 4, kBins = 64;
constexpr double kF = 23e6;

std::unique_ptr<msgs::MomentFrame> frame_with_diracs(std::vector<double>& ranges) {
  auto f = std::make_unique<msgs::MomentFrame>();
  f->width = kW;
  f->height = kH;
  f->m = 4;
  f->base_frequency_hz = kF;
  const std::size_t n = kW * kH;
  ranges.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    ranges[p] = 0.5 + 5.5 * double(p) / double(n);
    const double phi = 4 * std::numbers::pi * kF * ranges[p] / core::kSpeedOfLight;
    for (std::uint32_t j = 0; j <= 4; ++j) {
      const std::complex<double> b = (j == 0 ? 0.05 : 0.0) + std::polar(1.0, j * phi);
      f->moments_re[j * n + p] = float(b.real());
      f->moments_im[j * n + p] = j == 0 ? 0.0f : float(b.imag());
    }
    f->status[p] = std::uint8_t(core::PixelStatus::ok);
  }
  f->status[n - 1] = std::uint8_t(core::PixelStatus::saturated);  // written as zeros
  return f;
}

std::vector<float> read_cube(const std::string& path, std::string& kind) {
  Imf::InputFile file(path.c_str());
  const auto* k = file.header().findTypedAttribute<Imf::StringAttribute>("tofpipe.kind");
  kind = k ? k->value() : "";
  std::vector<float> cube(std::size_t(kBins) * kW * kH);
  Imf::FrameBuffer buffer;
  for (std::uint32_t t = 0; t < kBins; ++t) {
    char name[16];
    std::snprintf(name, sizeof name, "t%04u", t);
    buffer.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&cube[t * kW * kH]),
                                   sizeof(float), sizeof(float) * kW));
  }
  file.setFrameBuffer(buffer);
  file.readPixels(0, int(kH) - 1);
  return cube;
}

TEST(TransientExr, DensityPeaksAtTheDiracAndCumulativeReachesB0) {
  std::vector<double> ranges;
  const auto frame = frame_with_diracs(ranges);
  const std::string dir = std::filesystem::temp_directory_path() / "tofpipe_transient_test";
  std::filesystem::create_directories(dir);
  const double bin_m = core::kSpeedOfLight / (2 * kF) / kBins;
  const std::size_t n = kW * kH;

  write_transient_exr(dir + "/density.exr", *frame, {.bins = kBins});
  std::string kind;
  const auto density = read_cube(dir + "/density.exr", kind);
  EXPECT_EQ(kind, "density");
  for (std::size_t p = 0; p + 1 < n; ++p) {
    std::uint32_t best = 0;
    for (std::uint32_t t = 1; t < kBins; ++t)
      if (density[t * n + p] > density[best * n + p]) best = t;
    // Bin t samples the phase 2πt/N: the peak sample is within one bin of the Dirac.
    EXPECT_NEAR(best * bin_m, ranges[p], 1.01 * bin_m) << "pixel " << p;
  }
  for (std::uint32_t t = 0; t < kBins; ++t) EXPECT_EQ(density[t * n + n - 1], 0.0f);

  write_transient_exr(dir + "/cumulative.exr", *frame,
                      {.bins = kBins, .kind = TransientKind::cumulative});
  const auto cumulative = read_cube(dir + "/cumulative.exr", kind);
  EXPECT_EQ(kind, "cumulative");
  for (std::size_t p = 0; p + 1 < n; ++p) {
    // b₀ after biasing (raise b₀ by ≤ ε·b₀ = 4e-3 × 1.05).
    EXPECT_NEAR(cumulative[(kBins - 1) * n + p], 1.05, 6e-3) << p;
    for (std::uint32_t t = 1; t < kBins; ++t)
      EXPECT_GE(cumulative[t * n + p], cumulative[(t - 1) * n + p] - 1e-6f);
  }
  std::filesystem::remove_all(dir);
}

TEST(TransientExr, BadOptionsAndPathsAreClearErrors) {
  std::vector<double> ranges;
  const auto frame = frame_with_diracs(ranges);
  EXPECT_THROW(write_transient_exr("/tmp/x.exr", *frame, {.bins = 0}), std::invalid_argument);
  EXPECT_THROW(write_transient_exr("/nonexistent/dir/x.exr", *frame), std::runtime_error);
}

}  // namespace
}  // namespace tofpipe::range
