#include "tofpipe/calibration/moment_plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::calibration {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Two phases closer than this count as the same phase [rad].
constexpr double kSamePhaseRad = 1e-3;
// Relative tolerance of "the same frequency" and "j times the base frequency" (DDS ratios are
// exact, seed 000 Sec. 4.2; this only absorbs decimal rounding of plan files).
constexpr double kFrequencyTolerance = 1e-6;
// ‖M‖_F·‖M⁻¹‖_F above this: the phases are too close to separate a, Re b and Im b.
constexpr double kMaxCondition = 1e6;

bool same_frequency(double a, double b) {
  return std::abs(a - b) <= kFrequencyTolerance * std::max(std::abs(a), std::abs(b));
}

double wrap(double phase) {
  double w = std::fmod(phase, kTwoPi);
  return w < 0 ? w + kTwoPi : w;
}

int distinct_phases(const std::vector<double>& phases) {
  std::vector<double> wrapped;
  for (double p : phases) wrapped.push_back(wrap(p));
  std::sort(wrapped.begin(), wrapped.end());
  int distinct = 0;
  for (std::size_t i = 0; i < wrapped.size(); ++i)
    if (i == 0 || wrapped[i] - wrapped[i - 1] > kSamePhaseRad) ++distinct;
  // The first and last may be the same phase across 2π.
  if (distinct > 1 && wrapped.front() + kTwoPi - wrapped.back() <= kSamePhaseRad) --distinct;
  return distinct;
}

// Snaps a coefficient to the nearest multiple of 2⁻²⁰ when it is within 1e-12 of it.
double snap(double c) {
  const double grid = std::ldexp(1.0, 20);
  const double r = std::round(c * grid) / grid;
  return std::abs(c - r) <= 1e-12 ? r : c;
}

using Mat3 = std::array<std::array<double, 3>, 3>;

double frobenius(const Mat3& m) {
  double s = 0;
  for (auto& row : m)
    for (double v : row) s += v * v;
  return std::sqrt(s);
}

// Inverse of a 3×3 by cofactors; returns false if singular.
bool invert(const Mat3& m, Mat3& inv) {
  const double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  const double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  const double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  if (!(std::abs(det) > 0)) return false;
  inv[0][0] = c00 / det;
  inv[1][0] = c01 / det;
  inv[2][0] = c02 / det;
  inv[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
  inv[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
  inv[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
  inv[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
  inv[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
  inv[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
  return true;
}

// Design row of the bucket model i = a + ½(Re b cos ψ − Im b sin ψ).
std::array<double, 3> design_row(double psi) {
  return {1.0, snap(0.5 * std::cos(psi)), snap(-0.5 * std::sin(psi))};
}

void least_squares_weights(FrequencyGroup& g) {
  const std::size_t n = g.quads.size();
  Mat3 normal{};
  for (double psi : g.phases_rad) {
    const auto r = design_row(psi);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) normal[i][k] += r[i] * r[k];
  }
  Mat3 inv{};
  if (!invert(normal, inv) || frobenius(normal) * frobenius(inv) > kMaxCondition)
    throw std::invalid_argument(fmt::format(
        "capture plan: the phases of frequency_index {} ({:.6g} Hz) are too close together to "
        "separate ambient and the complex moment (normal matrix condition > {:g})",
        g.frequency_index, g.frequency_hz, kMaxCondition));
  g.ambient_weights.resize(n);
  g.real_weights.resize(n);
  g.imag_weights.resize(n);
  for (std::size_t q = 0; q < n; ++q) {
    const auto r = design_row(g.phases_rad[q]);
    std::array<double, 3> p{};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) p[i] += inv[i][k] * r[k];
    g.ambient_weights[q] = float(snap(p[0]));
    g.real_weights[q] = float(snap(p[1]));
    g.imag_weights[q] = float(snap(p[2]));
  }
}

bool is_heterodyne(const msgs::QuadSettings& q) {
  return q.light_frequency_hz > 0 && !same_frequency(q.light_frequency_hz, q.sensor_frequency_hz);
}

}  // namespace

std::string_view to_string(ZerothMoment mode) noexcept {
  switch (mode) {
    case ZerothMoment::low_frequency:
      return "low_frequency";
    case ZerothMoment::unmodulated:
      return "unmodulated";
    case ZerothMoment::estimated:
      return "estimated";
  }
  return "unknown";
}

std::optional<ZerothMoment> zeroth_moment_from_string(std::string_view name) noexcept {
  for (auto mode :
       {ZerothMoment::low_frequency, ZerothMoment::unmodulated, ZerothMoment::estimated})
    if (to_string(mode) == name) return mode;
  return std::nullopt;
}

MomentPlan analyse_plan(std::span<const msgs::QuadSettings> quads, std::uint32_t width,
                        std::uint32_t height) {
  if (width == 0 || height == 0 || width > msgs::Limits::MAX_WIDTH ||
      height > msgs::Limits::MAX_HEIGHT)
    throw std::invalid_argument(fmt::format("raw frame: size {}×{} is outside 1..{}×1..{}", width,
                                            height, msgs::Limits::MAX_WIDTH,
                                            msgs::Limits::MAX_HEIGHT));
  if (quads.size() > msgs::Limits::MAX_QUADS)
    throw std::invalid_argument(fmt::format("capture plan: quad_count {} > Limits.MAX_QUADS {}",
                                            quads.size(), msgs::Limits::MAX_QUADS));
  MomentPlan plan;
  plan.width = width;
  plan.height = height;
  plan.quads.assign(quads.begin(), quads.end());

  std::map<std::uint32_t, std::vector<std::uint32_t>> by_index;
  for (std::uint32_t q = 0; q < quads.size(); ++q) {
    const auto& s = quads[q];
    if (!std::isfinite(s.light_frequency_hz) || !std::isfinite(s.sensor_frequency_hz) ||
        !std::isfinite(s.phase_rad) || s.light_frequency_hz < 0)
      throw std::invalid_argument(fmt::format(
          "capture plan: quad {}: light_frequency_hz {} / sensor_frequency_hz {} / phase_rad {} "
          "must be finite and non-negative",
          q, s.light_frequency_hz, s.sensor_frequency_hz, s.phase_rad));
    if (is_heterodyne(s)) {
      plan.ignored_quads.push_back(q);
      continue;
    }
    if (s.frequency_index > msgs::Limits::MAX_ORDER)
      throw std::invalid_argument(
          fmt::format("capture plan: quad {}: frequency_index {} > Limits.MAX_ORDER {}", q,
                      s.frequency_index, msgs::Limits::MAX_ORDER));
    by_index[s.frequency_index].push_back(q);
  }
  if (by_index.empty() || by_index.rbegin()->first == 0)
    throw std::invalid_argument(
        "capture plan: no harmonic quads (frequency_index >= 1): nothing to compute moments from");
  plan.m = by_index.rbegin()->first;
  for (std::uint32_t j = 1; j <= plan.m; ++j)
    if (!by_index.count(j))
      throw std::invalid_argument(fmt::format(
          "capture plan: harmonic frequency_index {} is missing (the plan has m = {}; every "
          "j = 1..m needs its quads)",
          j, plan.m));

  plan.groups.resize(plan.m + 1);
  for (auto& [j, members] : by_index) {
    const auto& first = quads[members.front()];
    FrequencyGroup& g = plan.groups[j];
    g.frequency_index = j;
    g.frequency_hz = first.light_frequency_hz;
    for (std::uint32_t q : members) {
      const auto& s = quads[q];
      if (j == 0 && (s.light_frequency_hz == 0) != (first.light_frequency_hz == 0))
        throw std::invalid_argument(fmt::format(
            "capture plan: quad {}: frequency_index 0 mixes unmodulated (light_frequency_hz 0) "
            "and modulated quads (quad {} has {} Hz)",
            q, members.front(), first.light_frequency_hz));
      if (j == 0 && first.light_frequency_hz == 0) continue;  // the unmodulated pair, below
      if (!same_frequency(s.light_frequency_hz, g.frequency_hz))
        throw std::invalid_argument(
            fmt::format("capture plan: quad {}: light_frequency_hz {} differs from quad {}'s {} at "
                        "frequency_index {}",
                        q, s.light_frequency_hz, members.front(), g.frequency_hz, j));
      if (s.exposure_s != first.exposure_s || s.amplitude != first.amplitude ||
          s.phase_scheme != first.phase_scheme || s.phase_steps != first.phase_steps)
        throw std::invalid_argument(fmt::format(
            "capture plan: quad {}: exposure_s {} / amplitude {} / phase_scheme {} / phase_steps "
            "{} differ from quad {} ({} / {} / {} / {}) at frequency_index {}: the quads of one "
            "frequency must differ only in phase",
            q, s.exposure_s, s.amplitude, s.phase_scheme, s.phase_steps, members.front(),
            first.exposure_s, first.amplitude, first.phase_scheme, first.phase_steps, j));
      if (!(s.amplitude > 0))
        throw std::invalid_argument(fmt::format(
            "capture plan: quad {}: amplitude {} at frequency_index {}: a modulated quad needs "
            "light",
            q, s.amplitude, j));
      g.quads.push_back(q);
      g.phases_rad.push_back(s.phase_rad);
    }
    if (j == 0 && first.light_frequency_hz == 0) continue;
    if (!(g.frequency_hz > 0))
      throw std::invalid_argument(fmt::format(
          "capture plan: frequency_index {} has light_frequency_hz {}", j, g.frequency_hz));
    const int phases = distinct_phases(g.phases_rad);
    if (phases < 3)
      throw std::invalid_argument(fmt::format(
          "capture plan: frequency_index {} ({:.6g} Hz) has {} quad(s) at {} distinct phase(s); "
          "demodulation needs at least 3 distinct phases (four buckets: 0, 90, 180, 270 deg)",
          j, g.frequency_hz, g.quads.size(), phases));
    least_squares_weights(g);
  }

  plan.base_frequency_hz = plan.groups[1].frequency_hz;
  plan.phase_scheme = quads[plan.groups[1].quads.front()].phase_scheme;
  plan.phase_steps = quads[plan.groups[1].quads.front()].phase_steps;
  for (std::uint32_t j = 2; j <= plan.m; ++j) {
    const double expected = j * plan.base_frequency_hz;
    if (!same_frequency(plan.groups[j].frequency_hz, expected))
      throw std::invalid_argument(fmt::format(
          "capture plan: frequency_index {} is at {} Hz, expected {} × {} Hz = {} Hz (harmonic "
          "j must be at j·f)",
          j, plan.groups[j].frequency_hz, j, plan.base_frequency_hz, expected));
    const auto& s = quads[plan.groups[j].quads.front()];
    if (s.phase_scheme != plan.phase_scheme || s.phase_steps != plan.phase_steps)
      throw std::invalid_argument(fmt::format(
          "capture plan: frequency_index {}: phase_scheme {} / phase_steps {} differ from "
          "harmonic 1's {} / {}",
          j, s.phase_scheme, s.phase_steps, plan.phase_scheme, plan.phase_steps));
  }

  const auto zero = by_index.find(0);
  if (zero == by_index.end()) {
    plan.zeroth = ZerothMoment::estimated;
  } else if (quads[zero->second.front()].light_frequency_hz == 0) {
    plan.zeroth = ZerothMoment::unmodulated;
    const auto& members = zero->second;
    if (members.size() != 2)
      throw std::invalid_argument(fmt::format(
          "capture plan: unmodulated b0 needs exactly 2 quads at frequency_index 0 (light on, "
          "light off), the plan has {}",
          members.size()));
    const auto& a = quads[members[0]];
    const auto& b = quads[members[1]];
    if ((a.amplitude > 0) == (b.amplitude > 0))
      throw std::invalid_argument(fmt::format(
          "capture plan: unmodulated b0 quads {} and {} have amplitudes {} and {}: one must be "
          "on (> 0) and one off (0)",
          members[0], members[1], a.amplitude, b.amplitude));
    if (a.exposure_s != b.exposure_s)
      throw std::invalid_argument(fmt::format(
          "capture plan: unmodulated b0 quads {} and {} have exposure_s {} and {}: on − off "
          "removes ambient only at equal exposure",
          members[0], members[1], a.exposure_s, b.exposure_s));
    plan.light_on_quad = a.amplitude > 0 ? members[0] : members[1];
    plan.light_off_quad = a.amplitude > 0 ? members[1] : members[0];
  } else {
    plan.zeroth = ZerothMoment::low_frequency;
    plan.zeroth_frequency_hz = plan.groups[0].frequency_hz;
  }
  return plan;
}

bool matches_plan(const MomentPlan& plan, std::span<const msgs::QuadSettings> quads) noexcept {
  if (quads.size() != plan.quads.size()) return false;
  for (std::size_t q = 0; q < quads.size(); ++q) {
    const auto& a = quads[q];
    const auto& b = plan.quads[q];
    if (a.light_frequency_hz != b.light_frequency_hz ||
        a.sensor_frequency_hz != b.sensor_frequency_hz || a.phase_rad != b.phase_rad ||
        a.amplitude != b.amplitude || a.exposure_s != b.exposure_s ||
        a.frequency_index != b.frequency_index || a.phase_scheme != b.phase_scheme ||
        a.phase_steps != b.phase_steps)
      return false;
  }
  return true;
}

}  // namespace tofpipe::calibration
