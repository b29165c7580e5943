#include "tofpipe/calibration/calibration_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::calibration {
namespace {

std::string table_name(const CalibrationTable& t) {
  return t.source.empty() ? std::string("calibration table")
                          : "calibration table '" + t.source + "'";
}

bool same_frequency(double a, double b) {
  return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b));
}

// The moment the table is normalised by: b_0 if measured, b_1 if estimated.
std::uint32_t reference_moment(ZerothMoment zeroth) {
  return zeroth == ZerothMoment::estimated ? 1u : 0u;
}

}  // namespace

std::string TableReport::summary() const {
  std::string s = fmt::format("{} pixels, {} dead, {} non-finite values", pixels, dead_pixels,
                              non_finite_values);
  for (const auto& f : field_problems) s += "; " + f;
  for (const auto& e : examples) s += fmt::format("; pixel ({}, {}): {}", e.x, e.y, e.what);
  if (dead_pixels > examples.size() && !examples.empty()) s += "; ...";
  s += ok ? " — table OK" : " — table REJECTED";
  return s;
}

void CalibrationTable::allocate_for(const MomentPlan& plan) {
  width = plan.width;
  height = plan.height;
  m = plan.m;
  base_frequency_hz = plan.base_frequency_hz;
  zeroth = plan.zeroth;
  zeroth_frequency_hz = plan.zeroth_frequency_hz;
  phase_scheme = plan.phase_scheme;
  phase_steps = plan.phase_steps;
  c_re.assign((m + 1) * pixel_count(), 0.0f);
  c_im.assign((m + 1) * pixel_count(), 0.0f);
}

CalibrationTable CalibrationTable::record(const MomentPlan& plan,
                                          std::span<const DemodulatedFrame> takes,
                                          const RecordParams& params, RecordSummary* summary) {
  if (takes.empty() || takes.size() > kMaxTakes)
    throw std::invalid_argument(
        fmt::format("calibration record: {} takes given, need 1..{}", takes.size(), kMaxTakes));
  for (std::size_t t = 0; t < takes.size(); ++t)
    if (takes[t].width != plan.width || takes[t].height != plan.height || takes[t].m != plan.m)
      throw std::invalid_argument(fmt::format(
          "calibration record: take {} is {}×{} with m = {}, the plan is {}×{} with m = {}", t,
          takes[t].width, takes[t].height, takes[t].m, plan.width, plan.height, plan.m));
  if (!std::isfinite(params.calibration_path_m) || params.calibration_path_m < 0)
    throw std::invalid_argument(
        fmt::format("calibration record: calibration_path_m {} must be finite and >= 0",
                    params.calibration_path_m));

  TakeAverager averager;
  averager.prepare(plan.width, plan.height, plan.m, params.averaging);
  DemodulatedFrame mean;
  mean.allocate(plan.width, plan.height, plan.m);
  RecordSummary local;
  if (!averager.average(takes, mean, local.rejection))
    throw std::invalid_argument("calibration record: takes do not match the plan's size");
  if (local.rejection.all_rejected())
    throw std::invalid_argument(fmt::format(
        "calibration record: all {} takes were rejected as outliers (no two takes agree)",
        takes.size()));

  CalibrationTable table;
  table.allocate_for(plan);
  table.calibration_path_m = params.calibration_path_m;
  table.takes = local.rejection.takes - local.rejection.rejected_count;

  const std::size_t n = table.pixel_count();
  const std::uint32_t ref = reference_moment(plan.zeroth);
  // exp(−i·2π·f_j·L/c): the phase the calibration Dirac itself adds to moment j.
  std::vector<std::complex<double>> unrotate(plan.m + 1);
  for (std::uint32_t j = 0; j <= plan.m; ++j)
    unrotate[j] = std::polar(1.0, -core::kTwoPi * plan.frequency_of(j) * params.calibration_path_m /
                                      core::kSpeedOfLight);
  for (std::size_t p = 0; p < n; ++p) {
    const std::complex<double> r_ref =
        std::complex<double>(mean.re[ref * n + p], mean.im[ref * n + p]) * unrotate[ref];
    // Unmodulated b_0 is real and must be positive (light on brighter than off).
    const double signal = plan.zeroth == ZerothMoment::unmodulated ? r_ref.real() : std::abs(r_ref);
    if (mean.saturated[p]) {
      ++local.saturated_pixels;
      continue;  // c stays 0: dead
    }
    if (!(signal > params.min_signal) || !std::isfinite(signal)) {
      ++local.dark_pixels;
      continue;
    }
    const double inv = 1.0 / std::abs(r_ref);
    for (std::uint32_t j = 0; j <= plan.m; ++j) {
      std::complex<double> c =
          std::complex<double>(mean.re[j * n + p], mean.im[j * n + p]) * unrotate[j] * inv;
      if (plan.zeroth == ZerothMoment::estimated && j == 0) c = 1.0;
      if (plan.zeroth == ZerothMoment::unmodulated && j == 0) c = 1.0;  // real, > 0: exactly 1
      table.c_re[j * n + p] = float(c.real());
      table.c_im[j * n + p] = float(c.imag());
    }
  }
  if (summary) *summary = local;
  return table;
}

TableReport CalibrationTable::validate(const TableLimits& limits) const {
  TableReport report;
  report.pixels = pixel_count();
  const auto field = [&](std::string text) {
    report.field_problems.push_back(std::move(text));
    report.ok = false;
  };
  if (width == 0 || height == 0 || width > msgs::Limits::MAX_WIDTH ||
      height > msgs::Limits::MAX_HEIGHT)
    field(fmt::format("size {}×{} outside 1..{}×1..{}", width, height, msgs::Limits::MAX_WIDTH,
                      msgs::Limits::MAX_HEIGHT));
  if (m < 1 || m > msgs::Limits::MAX_ORDER)
    field(fmt::format("m = {} outside 1..{}", m, msgs::Limits::MAX_ORDER));
  if (!(base_frequency_hz > 0) || !std::isfinite(base_frequency_hz))
    field(fmt::format("base_frequency_hz = {} must be > 0", base_frequency_hz));
  if (zeroth == ZerothMoment::low_frequency &&
      (!(zeroth_frequency_hz > 0) || !std::isfinite(zeroth_frequency_hz)))
    field(fmt::format("zeroth_frequency_hz = {} must be > 0 for a low_frequency b0",
                      zeroth_frequency_hz));
  if (!std::isfinite(calibration_path_m) || calibration_path_m < 0)
    field(fmt::format("calibration_path_m = {} must be finite and >= 0", calibration_path_m));
  const std::size_t n = pixel_count();
  if (c_re.size() != (std::size_t(m) + 1) * n || c_im.size() != c_re.size()) {
    field(fmt::format("{} / {} factor values for {}×{} pixels × {} moments", c_re.size(),
                      c_im.size(), width, height, m + 1));
    return report;
  }
  if (!report.ok) return report;

  const std::uint32_t ref = reference_moment(zeroth);
  std::vector<float> median_gain(m + 1, 1.0f);
  {
    std::vector<float> gains;
    gains.reserve(n);
    for (std::uint32_t j = 0; j <= m; ++j) {
      gains.clear();
      for (std::size_t p = 0; p < n; ++p) {
        const float g = std::abs(factor(j, p));
        if (std::isfinite(g) && g > 0) gains.push_back(g);
      }
      if (gains.empty()) {
        median_gain[j] = 0;
        continue;
      }
      std::nth_element(gains.begin(), gains.begin() + gains.size() / 2, gains.end());
      median_gain[j] = gains[gains.size() / 2];
    }
  }
  for (std::size_t p = 0; p < n; ++p) {
    bool dead = false;
    const auto problem = [&](std::uint32_t j, std::string what) {
      if (report.examples.size() < limits.max_examples)
        report.examples.push_back(
            {std::uint32_t(p % width), std::uint32_t(p / width), j, std::move(what)});
    };
    bool finite = true;
    for (std::uint32_t j = 0; j <= m; ++j) {
      const float re = c_re[j * n + p], im = c_im[j * n + p];
      if (!std::isfinite(re)) {
        ++report.non_finite_values;
        problem(j, fmt::format("c{}.re is {}", j, re));
        finite = false;
      }
      if (!std::isfinite(im)) {
        ++report.non_finite_values;
        problem(j, fmt::format("c{}.im is {}", j, im));
        finite = false;
      }
    }
    if (!finite) {
      ++report.dead_pixels;
      continue;
    }
    const float ref_gain = std::abs(factor(ref, p));
    if (ref_gain == 0) {
      dead = true;
      problem(ref, fmt::format("c{} = 0: no calibration signal (dark or saturated)", ref));
    } else if (std::abs(ref_gain - 1.0f) > limits.normalisation_tolerance) {
      dead = true;
      problem(ref, fmt::format("|c{}| = {:.6g}, must be 1 (normalised to b0 = 1)", ref, ref_gain));
    }
    if (!dead && zeroth != ZerothMoment::low_frequency && (c_re[p] != 1.0f || c_im[p] != 0.0f)) {
      dead = true;
      problem(0, fmt::format("c0 = ({:.6g}, {:.6g}), must be exactly 1 for a {} b0", c_re[p],
                             c_im[p], to_string(zeroth)));
    }
    for (std::uint32_t j = 1; j <= m && !dead; ++j) {
      if (j == ref) continue;
      const float g = std::abs(factor(j, p));
      if (!(g >= limits.min_gain)) {
        dead = true;
        problem(j, fmt::format("|c{}| = {:.4g} < {} (dead: no modulation)", j, g, limits.min_gain));
      } else if (g < limits.min_relative_gain * median_gain[j]) {
        dead = true;
        problem(j, fmt::format("|c{}| = {:.4g} < {} × median {:.4g} (dead: no modulation)", j, g,
                               limits.min_relative_gain, median_gain[j]));
      } else if (g > limits.max_relative_gain * median_gain[j]) {
        dead = true;
        problem(j, fmt::format("|c{}| = {:.4g} > {} × median {:.4g} (dead reference)", j, g,
                               limits.max_relative_gain, median_gain[j]));
      }
    }
    if (dead) ++report.dead_pixels;
  }
  if (report.dead_pixels > 0 || report.non_finite_values > 0) report.ok = false;
  return report;
}

void CalibrationTable::check_compatible(const MomentPlan& plan, bool b0_estimated) const {
  const std::string name = table_name(*this);
  if (width != plan.width || height != plan.height)
    throw std::invalid_argument(
        fmt::format("{} is {}×{}, sensor is {}×{}", name, width, height, plan.width, plan.height));
  if (m < plan.m)
    throw std::invalid_argument(
        fmt::format("{}: m = {} but the capture plan measures m = {} harmonics", name, m, plan.m));
  if (!same_frequency(base_frequency_hz, plan.base_frequency_hz))
    throw std::invalid_argument(
        fmt::format("{}: base_frequency_hz = {} but the capture plan's harmonic 1 is at {} Hz",
                    name, base_frequency_hz, plan.base_frequency_hz));
  if (phase_scheme != plan.phase_scheme || phase_steps != plan.phase_steps)
    throw std::invalid_argument(fmt::format(
        "{}: phase_scheme {} / phase_steps {} but the capture plan uses {} / {} (seed 000 Sec. "
        "4.2: calibrate with the parameters you measure with)",
        name, phase_scheme, phase_steps, plan.phase_scheme, plan.phase_steps));
  if (b0_estimated) return;
  if (zeroth != plan.zeroth)
    throw std::invalid_argument(
        fmt::format("{}: zeroth_moment = {} but the capture plan measures b0 as {}", name,
                    to_string(zeroth), to_string(plan.zeroth)));
  if (zeroth == ZerothMoment::low_frequency &&
      !same_frequency(zeroth_frequency_hz, plan.zeroth_frequency_hz))
    throw std::invalid_argument(
        fmt::format("{}: zeroth_frequency_hz = {} but the capture plan's b0 quads are at {} Hz",
                    name, zeroth_frequency_hz, plan.zeroth_frequency_hz));
}

}  // namespace tofpipe::calibration
