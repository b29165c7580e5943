// Raw quads → uncalibrated complex moments per pixel (seed 000 Sec. 3.1, seed 002 Eqs. 3–5):
// each frequency's quads through its least-squares weights (moment_plan.hpp), b_0 from the
// plan's zeroth-moment mode, the ambient level, a saturation mask and the noise variance of b_0
// (from the pixel's own buckets through the sensor noise model, for the no-signal test).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tofpipe/calibration/moment_plan.hpp"
#include "tofpipe/msgs/raw_frame.hpp"

namespace tofpipe::calibration {

/// The sensor's noise model (sim/scene.hpp SensorSpec has the same fields and defaults): a bucket
/// q [DN] holds (q − black_level_dn)·conversion_gain_e_per_dn photo-electrons with Poisson shot
/// noise, plus read noise, so var(q) = max(q − black, 0) / g + (read_noise_electrons / g)² [DN²].
struct SensorNoise {
  float conversion_gain_e_per_dn = 5.0f;  ///< g [e/DN], > 0
  float read_noise_electrons = 6.0f;      ///< RMS [e], ≥ 0
  float black_level_dn = 64.0f;           ///< ADC offset [DN], ≥ 0
};

/// Demodulated (not yet calibrated) moments of one take, planar structure of arrays:
///   Re b_j(pixel) = re[j·pixels + pixel], j = 0..m (same for im).
/// b_0: low_frequency → the complex moment at the low frequency; unmodulated → on − off (real);
/// estimated → 0. All values in [DN].
struct DemodulatedFrame {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t m = 0;
  std::vector<float> re;                ///< (m+1)·pixels [DN]
  std::vector<float> im;                ///< (m+1)·pixels [DN]
  std::vector<float> ambient;           ///< a per pixel: ambient + DC (incl. black level) [DN]
  std::vector<std::uint8_t> saturated;  ///< 1 if any bucket used was ≥ saturation_level
  /// Per pixel: variance of b_0 per quadrature [DN²], σ²(b_0) = ½ Σ_k (wr_k² + wi_k²)·var(q_k)
  /// over the low-frequency quads (the noise of |b_0| at high SNR, and the Rayleigh parameter of
  /// |b_0| of pure noise); unmodulated: var(on) + var(off) (b_0 is real); estimated: 0.
  std::vector<float> b0_variance;

  /// Sizes every plane (setup time; allocates). Values are zeroed.
  void allocate(std::uint32_t width, std::uint32_t height, std::uint32_t m);
  std::size_t pixel_count() const noexcept { return std::size_t(width) * height; }
  std::span<float> re_plane(std::uint32_t j) noexcept {
    return {re.data() + j * pixel_count(), pixel_count()};
  }
  std::span<float> im_plane(std::uint32_t j) noexcept {
    return {im.data() + j * pixel_count(), pixel_count()};
  }
  std::span<const float> re_plane(std::uint32_t j) const noexcept {
    return {re.data() + j * pixel_count(), pixel_count()};
  }
  std::span<const float> im_plane(std::uint32_t j) const noexcept {
    return {im.data() + j * pixel_count(), pixel_count()};
  }
};

enum class DemodulationResult : std::uint8_t {
  ok = 0,
  size_mismatch,  ///< the frame's width/height differ from the plan's (or the output's)
  plan_mismatch,  ///< the frame's quads differ from the analysed plan (a new plan: re-prepare)
};

class MomentDemodulator {
 public:
  /// Analyses the plan (throws std::invalid_argument, see analyse_plan, and for a noise model
  /// with g ≤ 0 or a negative / non-finite field, naming it).
  void prepare(std::span<const msgs::QuadSettings> quads, std::uint32_t width, std::uint32_t height,
               const SensorNoise& noise = {});
  /// Convenience: the plan of this frame's quads and size.
  void prepare(const msgs::RawFrame& layout, const SensorNoise& noise = {});

  /// Demodulates one raw frame into `out` (which must be allocated for the plan's size and m).
  /// noexcept, allocation-free. Same as check() and then demodulate_pixels() of every pixel.
  DemodulationResult demodulate(const msgs::RawFrame& raw, DemodulatedFrame& out) const noexcept;

  /// The size and plan checks of demodulate() alone; touches nothing.
  DemodulationResult check(const msgs::RawFrame& raw, const DemodulatedFrame& out) const noexcept;
  /// The pixel work of demodulate() for pixels [first, last) only, of a frame that passed check()
  /// (last ≤ pixel count). Every pixel's outputs depend on its own buckets only, so disjoint
  /// ranges may run concurrently (the calibration node's row bands) and any split gives the
  /// same bits as demodulate(). noexcept, allocation-free.
  void demodulate_pixels(const msgs::RawFrame& raw, DemodulatedFrame& out, std::size_t first,
                         std::size_t last) const noexcept;

  const MomentPlan& plan() const noexcept { return plan_; }
  const SensorNoise& noise() const noexcept { return noise_; }
  bool prepared() const noexcept { return prepared_; }

 private:
  MomentPlan plan_;
  SensorNoise noise_;
  bool prepared_ = false;
};

}  // namespace tofpipe::calibration
