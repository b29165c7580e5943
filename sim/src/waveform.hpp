// Fourier coefficients of the modulation waveforms and the in-exposure phase schemes (internal to
// tofpipe::sim; docs/sim-sensor-model.md). Convention: a waveform s(x) of one period, range
// [0, 1], centred on x = 0 (the light pulse / gate window is symmetric about its phase
// reference), so s(x) = Σ_h C_h e^{ihx} with real C_h = C_{−h}.
#pragma once

#include <array>
#include <complex>
#include <cstdint>

#include "tofpipe/sim/scene.hpp"

namespace tofpipe::sim::detail {

inline constexpr std::uint32_t kMaxHarmonic = 31;  ///< c_0..c_31 (effective_correlation)
inline constexpr std::uint32_t kMaxPhaseSteps = 64;

/// C_0..C_31 of a waveform, zero above spec.harmonics (the band limit):
///   sine      ½ + ½cos x                   C_0 = ½, C_1 = ¼
///   square    1 on |x| < πD (duty D)       C_0 = D, C_h = sin(πhD)/(πh)
///   triangle  1 − |x|/π                    C_0 = ½, C_h = 2/(π²h²) for odd h, 0 for even h
std::array<double, kMaxHarmonic + 1> waveform_coefficients(const WaveformSpec& spec) noexcept;

/// Sub-exposures of a phase scheme (seed 000 Sec. 4.1). Sub-exposure k lasts τ_k·T, starts at
/// start_k·T and shifts the effective modulation to s(φ − θ_k) (the gate runs at ψ − θ_k).
/// The shifts are re-centred (θ_k ← θ_k − θ̄ with θ̄ = −arg Σ τ_k e^{−iθ_k}) so that the
/// scheme's fundamental factor F_1 is real and positive: a scheme changes the harmonic content,
/// never the phase reference ψ.
struct PhaseSchemeTable {
  std::uint32_t count = 1;
  std::array<double, kMaxPhaseSteps> shift_rad{};  ///< θ_k − θ̄ [rad]
  std::array<double, kMaxPhaseSteps> share{};      ///< τ_k, Σ = 1 [1]
  std::array<double, kMaxPhaseSteps> start{};      ///< Σ_{j<k} τ_j [1]
};

/// single: one step; harmonic_cancellation: θ_k = kπ/(n+1), τ_k ∝ sin((k+1)π/(n+1)) (Payne
/// 2010, seed 000 Sec. 4.1); arccos: θ_k = arccos(1 − (2k+1)/n), τ_k = 1/n (seed 000 Eq. 3).
/// steps is clamped to 1..kMaxPhaseSteps.
PhaseSchemeTable phase_scheme_table(PhaseScheme scheme, std::uint32_t steps) noexcept;

/// F_h = Σ_k τ_k e^{−ihθ_k}: what the scheme multiplies gate harmonic h by (static light).
std::complex<double> scheme_factor(const PhaseSchemeTable& table, std::uint32_t harmonic) noexcept;

/// Γ_h(Δ) = Σ_k τ_k e^{−ihθ_k}·(1/(τ_k T))∫_{start_k T}^{(start_k+τ_k)T} e^{i2πΔt} dt: the scheme
/// factor of a component beating at Δ [Hz] over an exposure T [s] starting at t = 0
/// (= F_h for Δ = 0). Each sub-exposure contributes e^{iπΔT(2 start_k + τ_k)}·sinc(ΔTτ_k).
std::complex<double> beat_scheme_factor(const PhaseSchemeTable& table, std::uint32_t harmonic,
                                        double beat_hz, double exposure_s) noexcept;

/// sin(πx)/(πx), 1 at 0.
double sinc_pi(double x) noexcept;

}  // namespace tofpipe::sim::detail
