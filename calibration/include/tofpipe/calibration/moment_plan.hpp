// What a frame's quads can yield as trigonometric moments b_0..b_m (seed 000 Secs. 3.1, 4.3):
// the quads grouped by frequency_index, the b_0 mode the plan implies, and for every group the
// least-squares demodulation weights, computed once at prepare time.
//
// Bucket model (core/baselines.hpp): quad q at sensor phase ψ_q reads
//    i_q = a + ½·Re(b·e^{iψ_q}) = a + ½(Re b·cos ψ_q − Im b·sin ψ_q)          [DN]
// with a the ambient + DC level. For the quads of one frequency this is linear in x = (a, Re b,
// Im b): i = A·x with rows (1, ½cos ψ_q, −½sin ψ_q). The least-squares solution is x = P·i with
// the 3×N pseudo-inverse P = (AᵀA)⁻¹Aᵀ. All quads of a group share exposure and amplitude
// (checked), so they have equal noise and equal weights are the weighted least squares. For ψ = 0,
// 90°, 180°, 270° P is exactly ((¼,¼,¼,¼), (1,0,−1,0), (0,−1,0,1)): the four-bucket formula b = (i0
// − i180) + i(i270 − i90) (seed 002 Eq. 3). Coefficients within 1e-12 of a multiple of 2⁻²⁰ are
// snapped to it, so rounding of cos(π/2) does not spoil that identity.
//
// b_0 modes (sim/scene.hpp ZerothMoment uses the same numbers):
//   low_frequency: ≥ 3 phases at frequency_index 0 with a modulated light (seed 000 Sec. 4.3:
//                  900 kHz); |b| there ≈ b_0, the calibration removes the offset phase;
//   unmodulated:   two quads at frequency_index 0 with light frequency 0, one with amplitude > 0
//                  (light on, constant) and one with amplitude 0 (light off): b_0 ∝ on − off;
//   estimated:     no quads at frequency_index 0; b_0 comes from core::estimate_b0 (Sec. 4.3).
// Quads whose sensor frequency differs from the light frequency are heterodyne (Doppler, seed 002
// Eqs. 6–8): not moments, listed in ignored_quads.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "tofpipe/msgs/quad_settings.hpp"

namespace tofpipe::calibration {

enum class ZerothMoment : std::uint8_t { low_frequency = 0, unmodulated = 1, estimated = 2 };

std::string_view to_string(ZerothMoment mode) noexcept;
std::optional<ZerothMoment> zeroth_moment_from_string(std::string_view name) noexcept;

/// The quads of one frequency_index and their least-squares demodulation weights.
struct FrequencyGroup {
  std::uint32_t frequency_index = 0;
  double frequency_hz = 0;             ///< light = sensor frequency [Hz]
  std::vector<std::uint32_t> quads;    ///< indices into the frame's quads
  std::vector<double> phases_rad;      ///< ψ_q of those quads [rad]
  std::vector<float> ambient_weights;  ///< row 0 of P: a = Σ w_q i_q
  std::vector<float> real_weights;     ///< row 1 of P: Re b
  std::vector<float> imag_weights;     ///< row 2 of P: Im b
};

struct MomentPlan {
  std::uint32_t width = 0;       ///< [px]
  std::uint32_t height = 0;      ///< [px]
  std::uint32_t m = 0;           ///< harmonics b_1..b_m
  double base_frequency_hz = 0;  ///< frequency of harmonic 1 [Hz]
  ZerothMoment zeroth = ZerothMoment::estimated;
  double zeroth_frequency_hz = 0;  ///< low_frequency: its frequency [Hz]; else 0
  std::uint32_t phase_scheme = 0;  ///< in-exposure phase scheme of the harmonic quads
  std::uint32_t phase_steps = 1;   ///< its n
  /// groups[j] for j = 0..m; groups[0] is empty unless zeroth == low_frequency.
  std::vector<FrequencyGroup> groups;
  std::uint32_t light_on_quad = 0;           ///< unmodulated: the quad with constant light
  std::uint32_t light_off_quad = 0;          ///< unmodulated: the quad with the light off
  std::vector<std::uint32_t> ignored_quads;  ///< heterodyne quads (not moments)
  std::vector<msgs::QuadSettings> quads;     ///< the analysed plan (frames must match it)

  std::size_t pixel_count() const noexcept { return std::size_t(width) * height; }
  /// Frequency [Hz] whose phase a return at optical path length L adds to moment j:
  /// 2π·frequency_of(j)·L/c. j = 0: zeroth_frequency_hz (0 unless low_frequency).
  double frequency_of(std::uint32_t j) const noexcept {
    return j == 0 ? zeroth_frequency_hz : double(j) * base_frequency_hz;
  }
};

/// Analyses the quads of a frame (or plan). Throws std::invalid_argument naming the quad, the
/// field and the value when the plan cannot yield moments: no harmonics, a missing harmonic,
/// fewer than 3 distinct phases at one frequency, frequencies that are not j·f, quads of one
/// frequency with different exposure / amplitude / phase scheme, a broken unmodulated pair,
/// width/height outside msgs::Limits.
MomentPlan analyse_plan(std::span<const msgs::QuadSettings> quads, std::uint32_t width,
                        std::uint32_t height);

/// True if `quads` are the quads the plan was analysed from (same count and settings except the
/// exposure start stamps). noexcept: the per-frame plan check.
bool matches_plan(const MomentPlan& plan, std::span<const msgs::QuadSettings> quads) noexcept;

}  // namespace tofpipe::calibration
