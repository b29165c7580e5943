#include "tofpipe/range/transient_exr.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::range {

void write_transient_exr(const std::string& path, const msgs::MomentFrame& frame,
                         const TransientOptions& options) {
  using msgs::Limits;
  if (options.bins == 0 || options.bins > 4096)
    throw std::invalid_argument("transient: bins = " + std::to_string(options.bins) +
                                ": must lie in 1..4096");
  if (frame.width == 0 || frame.width > Limits::MAX_WIDTH || frame.height == 0 ||
      frame.height > Limits::MAX_HEIGHT || frame.m == 0 || frame.m > Limits::MAX_ORDER ||
      !(frame.base_frequency_hz > 0.0))
    throw std::invalid_argument("transient: moment frame " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + " m = " + std::to_string(frame.m) +
                                ": size, order or base frequency out of range");
  const std::size_t n = std::size_t(frame.width) * frame.height;
  const std::uint32_t bins = options.bins;
  std::vector<float> cube(std::size_t(bins) * n, 0.0f);  // plane per bin
  const core::MeseFrameEvaluator<float> evaluator{static_cast<int>(bins)};
  std::vector<float> density(bins);
  std::vector<double> mass(bins);
  for (std::size_t p = 0; p < n; ++p) {
    const auto s = core::PixelStatus(frame.status[p]);
    if (s != core::PixelStatus::ok && s != core::PixelStatus::biased) continue;
    if (options.kind == TransientKind::density) {
      std::array<core::Complex<float>, core::kMaxSize> b{};
      for (std::uint32_t j = 0; j <= frame.m; ++j)
        b[j] = {frame.moments_re[j * n + p], j == 0 ? 0.0f : frame.moments_im[j * n + p]};
      const auto model = core::mese_prepare_biased<float>(
          std::span<const core::Complex<float>>(b.data(), frame.m + 1), options.relative_bias);
      if (model.status != core::PixelStatus::ok && model.status != core::PixelStatus::biased)
        continue;
      if (!evaluator.evaluate(model, density)) continue;
      for (std::uint32_t t = 0; t < bins; ++t)
        cube[t * n + p] = std::isfinite(density[t]) ? density[t] : 0.0f;
    } else {
      std::array<core::Complex<double>, core::kMaxSize> b{};
      for (std::uint32_t j = 0; j <= frame.m; ++j)
        b[j] = {frame.moments_re[j * n + p], j == 0 ? 0.0 : frame.moments_im[j * n + p]};
      const std::span<core::Complex<double>> work(b.data(), frame.m + 1);
      core::bias<double>(work, double(options.relative_bias), core::BiasMode::raise_b0);
      const auto cumulative =
          core::mese_cumulative_prepare(std::span<const core::Complex<double>>(work));
      if (!core::mese_cumulative_frame(cumulative, mass)) continue;
      double sum = 0;
      for (std::uint32_t t = 0; t < bins; ++t) {
        sum += mass[t];
        cube[t * n + p] = std::isfinite(sum) ? float(sum) : 0.0f;
      }
    }
  }

  const double unambiguous = core::kSpeedOfLight / (2.0 * frame.base_frequency_hz);
  char text[64];
  try {
    Imf::Header header(int(frame.width), int(frame.height));
    std::snprintf(text, sizeof text, "%.9g", unambiguous / bins);
    header.insert("tofpipe.bin_width_m", Imf::StringAttribute(text));
    std::snprintf(text, sizeof text, "%.9g", unambiguous);
    header.insert("tofpipe.unambiguous_range_m", Imf::StringAttribute(text));
    header.insert(
        "tofpipe.kind",
        Imf::StringAttribute(options.kind == TransientKind::density ? "density" : "cumulative"));
    std::vector<std::string> names(bins);
    for (std::uint32_t t = 0; t < bins; ++t) {
      std::snprintf(text, sizeof text, "t%04u", t);
      names[t] = text;
      header.channels().insert(names[t], Imf::Channel(Imf::FLOAT));
    }
    Imf::FrameBuffer buffer;
    for (std::uint32_t t = 0; t < bins; ++t)
      buffer.insert(names[t], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&cube[t * n]),
                                         sizeof(float), sizeof(float) * frame.width));
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(buffer);
    file.writePixels(int(frame.height));
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot write the transient EXR: " + e.what());
  }
}

}  // namespace tofpipe::range
