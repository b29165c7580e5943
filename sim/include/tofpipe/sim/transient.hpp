// Per-pixel transient impulse responses as the renderer produces them and the sensor model
// consumes them: h(L) over optical path length L [m] (light source → scene → camera), kept
// analytic wherever the light transport allows so that ideal moments are exact:
//   * Dirac returns (direct, mirror paths): w·δ(L − L_k);
//   * exponentially modified Gaussians (subsurface, seed 000 Fig. 11b): w·EMG(L; L_k, σ, λ);
//   * a binned continuous part (diffuse interreflection, fog, external cubes): bins of width ΔL,
//     each bin's weight spread uniformly over the bin.
// Each part belongs to one light source (its modulation decides how the sensor sees it).
//
// The characteristic function at a modulation frequency ν [Hz] is what the sensor needs:
//   H(ν) = ∫ h(L) e^{+i 2π ν L / c} dL
// (our moment convention, core/conventions.hpp: b_j = H(j·f) for one light of frequency f).
//   Dirac   w e^{iκL_k}                              κ = 2πν/c [rad/m]
//   EMG     w e^{iκL_k} e^{−κ²σ²/2} / (1 − iκ·decay)  (Gaussian · exponential, decay = 1/λ [m])
//   bin     w e^{iκ(L_0 + ΔL/2)} · sinc(κΔL/2)      (box of width ΔL starting at L_0)
#pragma once

#include <complex>
#include <cstdint>
#include <span>
#include <vector>

namespace tofpipe::sim {

enum class ReturnKind : std::uint8_t { dirac, emg };

/// One analytic return.
struct PathReturn {
  float path_length_m = 0;  ///< L_k: optical path length (light → … → camera) [m]
  float weight = 0;         ///< w [a.u.] (scene.hpp photometric scale)
  float path_rate_mps = 0;  ///< dL/dt at the frame time (m/s); < 0 when approaching
  float sigma_m = 0;        ///< EMG Gaussian width [m] (0 for Dirac)
  float decay_m = 0;        ///< EMG exponential mean [m] (0 = Gaussian only)
  std::uint8_t light = 0;   ///< index into Scene::lights
  ReturnKind kind = ReturnKind::dirac;
  std::uint8_t bounces = 0;  ///< 0 = direct, ≥ 1 via mirrors / interreflection (indirect)
};

/// Transients of one camera's pixels at one time. Pixel index = y·width + x.
struct TransientImage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  double time_s = 0;  ///< scene time this was rendered for [s]

  /// Analytic returns, CSR: pixel p owns returns[return_begin[p] .. return_begin[p + 1]).
  std::vector<PathReturn> returns;
  std::vector<std::uint32_t> return_begin;  ///< width·height + 1 entries

  /// Continuous part, dense: `bin_count` bins per pixel and per continuous light, bin b of pixel p
  /// for block c at bins[(c·pixels + p)·bin_count + b], covering [bin_start_m + b·ΔL, +ΔL).
  /// Empty (bin_count = 0) when the scene has no diffuse interreflection, fog or cube.
  double bin_start_m = 0;  ///< [m]
  double bin_width_m = 0;  ///< ΔL [m]
  std::uint32_t bin_count = 0;
  std::vector<std::uint8_t> bin_lights;  ///< light index of each continuous block c
  std::vector<float> bins;               ///< weight per bin [a.u.]

  // ---- exact ground truth per pixel (filled by the renderer) --------------------------------
  std::vector<float> first_range_m;        ///< range to the first surface along the pixel ray [m]
                                           ///< (0 where the ray hits nothing)
  std::vector<float> radial_velocity_mps;  ///< of that surface, > 0 approaching (core/doppler)
  std::vector<float> direct;               ///< direct component weight [a.u.] (all lights)
  std::vector<float> indirect;             ///< indirect (global) component weight [a.u.]

  std::size_t pixel_count() const noexcept { return std::size_t(width) * height; }
  void resize(std::uint32_t width, std::uint32_t height);  ///< clears everything, sizes GT + CSR
};

/// H(ν) of one pixel restricted to light `light` (see file comment). noexcept, no allocation.
std::complex<double> characteristic(const TransientImage& image, std::size_t pixel,
                                    std::uint32_t light, double frequency_hz) noexcept;

/// H(ν) of one pixel's binned continuous part only, restricted to light `light`.
std::complex<double> binned_characteristic(const TransientImage& image, std::size_t pixel,
                                           std::uint32_t light, double frequency_hz) noexcept;

/// H(ν) of one analytic return.
std::complex<double> characteristic(const PathReturn& r, double frequency_hz) noexcept;

}  // namespace tofpipe::sim
