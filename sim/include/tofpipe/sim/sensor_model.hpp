// The physical sensor model: what a quad (one exposure, msgs/QuadSettings.msg) reads in [DN] for
// a pixel whose transient is known (transient.hpp). Seed 000 Sec. 4, seed 002 Secs. 3–5.
//
// Signal. Light l is modulated by s_L (WaveformSpec, range [0, 1], Fourier coefficients L_h), the
// pixel's gate by s_S (S_h). A quad integrates over [t0, t0 + T] the product of the gate at
// sensor frequency f_S and phase ψ with the returning light. For one light at f_L:
//   e = T·k·[ S_0·(ambient + Σ_l L_0,l·a_l·H_l(0)) + 2 Re Σ_{h≥1} S_h conj(L_h) e^{ihψ} a H(h f_L)
//   G_h ]
// with k the photometric gain [e/s per a.u.] times the pixel's fixed-pattern gain, a the light's
// DDS amplitude, H the transient's characteristic function (transient.hpp), and the
// finite-exposure factor G_h = (1/T)∫_{t0}^{t0+T} e^{i2πh(f_S − f_L')t} dt, f_L' = f_L·(1 +
// Doppler)· (1 + clock offset): 1 for homodyne static light, sinc(hΔfT)·e^{iπhΔf(2t0+T)} otherwise
// (seed 002 Eq. 8 heterodyne, Eqs. 9–10 other devices' light, their beat). Cross terms h ≠ h' (MHz
// apart) integrate to < 1/(2π Δf T) ≈ 1e-5 and are dropped.
//   Phase schemes (QuadSettings.phase_scheme) replace S_h by S_h·Σ_k τ_k e^{ihθ_k} (time shares
//   τ_k,
// shifts θ_k): harmonic cancellation (Payne 2010) and arccos-phase sampling (seed 000 Eq. 3).
// Noise. Photon shot noise is Poisson in electrons (exact inversion below 30 e, a continuity-
// corrected normal above), read noise Gaussian, then full-well clipping, conversion gain, black
// level, ADC rounding and clipping at 2^bits − 1. Calibration targets: per-pixel phase and gain
// fixed pattern (spatially smooth, seeded), thermal drift of the modulation delay, outlier takes
// (a synchronisation glitch: a random phase slip of all quads of one take, seed 000 Sec. 6).
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <memory>
#include <span>

#include "tofpipe/msgs/quad_settings.hpp"
#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/transient.hpp"

namespace tofpipe::sim {

inline constexpr std::uint32_t kMaxLights = 8;

/// What one light source does during one quad's exposure (from its device's plan, same slot).
struct LightDrive {
  bool on = false;              ///< modulated and emitting during this exposure
  double frequency_hz = 0;      ///< light modulation frequency; 0 = constant (unmodulated) light
  double phase_rad = 0;         ///< light phase relative to its device's sensor reference [rad]
  float amplitude = 1;          ///< DDS amplitude [0, 1]
  double clock_offset_ppm = 0;  ///< the light's device oscillator error [ppm]
};

/// One quad to simulate: the camera's own settings plus what every light does meanwhile.
struct QuadDrive {
  msgs::QuadSettings sensor{};  ///< this camera's quad (sensor frequency, ψ, exposure, scheme)
  double start_s = 0;           ///< exposure start, scene time [s]
  std::array<LightDrive, kMaxLights> lights{};
};

/// Per-frame facts the sensor model decided (for ground truth and tests).
struct ExposureInfo {
  bool outlier = false;                ///< this take carries a synchronisation glitch
  double glitch_phase_rad = 0;         ///< its phase slip at the base frequency [rad]
  double drift_delay_s = 0;            ///< thermal drift of the modulation delay at this frame [s]
  std::uint32_t saturated_pixels = 0;  ///< pixel·quads clipped at full well or ADC maximum
  bool valid = false;  ///< false: expose() wrote nothing (not prepared, or spans that do not match)
};

/// Effective Fourier coefficients of the correlation (gate × light) for one quad's scheme:
/// c_h = S_h·conj(L_h)·F_h, F_h = Σ_k τ_k e^{−ih(θ_k − θ̄)} (the scheme's sub-exposure k shifts
/// the effective modulation to s(φ − θ_k), seed 000 Sec. 4.1 / Eq. 3; θ̄ re-centres the shifts
/// so that F_1 is real and positive: a scheme changes the harmonic content, not the phase
/// reference). h = 0..31, zero above the band limits. Exposed for tests and docs (Fig. 3).
std::array<std::complex<double>, 32> effective_correlation(const WaveformSpec& light,
                                                           const WaveformSpec& sensor,
                                                           PhaseScheme scheme,
                                                           std::uint32_t steps) noexcept;

class SensorModel {
 public:
  /// Validates the camera's SensorSpec (throws std::invalid_argument naming the field and
  /// value) and draws its fixed-pattern maps from the device (SensorSpec::fpn_seed, else the
  /// camera's sensor_id), independent of the noise seed (render.seed).
  SensorModel(const Scene& scene, std::uint32_t camera);
  ~SensorModel();
  SensorModel(SensorModel&&) noexcept;
  SensorModel& operator=(SensorModel&&) noexcept;

  /// The expensive, time-independent part: expected electrons of every quad from `transient`
  /// (and the phasors that drift, glitches and beats rotate later). Allocates. Throws
  /// std::invalid_argument (field and value) for a transient of the wrong size, bad light
  /// indices or out-of-range drives. The transient is taken as the scene at the start of
  /// the earliest of these quads (render each frame at its start): moving returns are carried
  /// over start_s − min start_s, so start_s may be absolute or frame-relative. Moving returns
  /// are exact for these quads' relative timing (re-precompute moving scenes per frame); static
  /// ones for any later start (expose rotates free-running beats by the start_s shift).
  void precompute(const TransientImage& transient, std::span<const QuadDrive> quads);

  /// One take: drift, glitch, beat phases at the quads' start times, shot and read noise, ADC.
  /// Writes quads.size() planar images of width·height [DN]. Randomness is a pure function of
  /// (scene seed, camera, frame_index). noexcept and allocation-free. `quads` must be the
  /// precomputed drives (only start_s may differ); otherwise nothing is written and
  /// info->valid is false.
  void expose(std::uint64_t frame_index, std::span<const QuadDrive> quads,
              std::span<std::uint16_t> quad_images, ExposureInfo* info = nullptr) const noexcept;

  /// Noise-free expected value of one quad at one pixel [DN, unclipped, unquantised] (tests).
  double expected_dn(std::size_t quad, std::size_t pixel) const noexcept;

  /// [DN per a.u.]: what a perfectly calibrated b_0 reads per unit weight of the camera's own
  /// light (ground truth scale, msgs/GroundTruth), for a static Dirac, pixel gain 1, no drift:
  ///   low_frequency: |(i0 − i180) + i(i270 − i90)| of the frequency_index 0 quads at ψ = 0, 90°,
  ///                  180°, 270° (own light modulated);
  ///   unmodulated:   (quad with the own light constant − quad with it off), frequency_index 0;
  ///   estimated:     as low_frequency but with the frequency_index 1 quads (the scale b_1..b_m
  ///                  are read in).
  /// The own light is the first Scene light whose device is this camera; 0 if none or no such
  /// quads. Not a hot path (allocates a little).
  double zeroth_moment_gain(std::span<const QuadDrive> quads) const noexcept;

  /// Incremental precompute (default on): precompute() keeps the start-independent part of
  /// every field (fixed pattern × static returns and bins) and, on the next call, re-evaluates it
  /// only for pixels whose static returns or bins changed and for keys (frequencies, harmonics,
  /// exposure, scheme) not seen last time; moving returns are always re-evaluated. The results are
  /// bit-identical to a full precompute (off: every call starts from scratch, less memory).
  void set_incremental_precompute(bool enabled);
  bool incremental_precompute() const noexcept;
  /// Static-part pixel evaluations (pixels × field families) the last precompute() made (tests,
  /// benchmarks): 0 when nothing static changed.
  std::size_t last_precompute_pixel_evaluations() const noexcept;

  /// Threads that expose() splits its rows over, the caller included (default 1: no pool).
  /// Creates the fixed worker pool here (allocates; not while expose() runs; 1..64, else throws
  /// std::invalid_argument). The output does not depend on it.
  void set_thread_count(unsigned threads);
  unsigned thread_count() const noexcept;

  std::uint16_t saturation_level() const noexcept;  ///< 2^adc_bits − 1 [DN]
  /// Per-pixel fixed-pattern delay of the modulation chain [s]: phase 2π·ν·delay at frequency ν
  /// (SensorSpec::fpn_phase_rad is its RMS in phase at the camera's base frequency).
  std::span<const float> fpn_delay_s() const noexcept;
  std::span<const float> fpn_gain() const noexcept;  ///< per pixel [1]

 private:
  friend class SensorRowPool;  // expose()'s worker threads (sensor_model.cpp)
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tofpipe::sim
