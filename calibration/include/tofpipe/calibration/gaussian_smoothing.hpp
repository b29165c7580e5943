// Masked (normalised) separable Gaussian smoothing of moment planes: the optional spatial
// denoising of the calibration node (σ default 0.6 px). Moments are linear in h, so smoothing
// them is smoothing the transient image (a mixture of neighbours' responses).
//
//   g_k = exp(−k²/(2σ²)) / Σ_l exp(−l²/(2σ²)),  k = −r..r, r = ⌈3σ⌉    (Σ g_k = 1)
//   out(p) = Σ_q g(q − p)·w(q)·v(q) / Σ_q g(q − p)·w(q)                (normalised convolution)
// with w the validity mask: saturated, invalid or rejected pixels neither contribute nor get
// smoothed (they keep their own value), the image border renormalises, so a constant field stays
// constant everywhere.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace tofpipe::calibration {

class GaussianSmoother {
 public:
  /// sigma_px > 0 (and ≤ 16). Allocates the kernel and scratch. Throws std::invalid_argument.
  void prepare(std::uint32_t width, std::uint32_t height, float sigma_px);

  /// Sets the validity mask (1 = valid) and computes the normalisation Σ g·w. noexcept.
  /// Returns false for a size mismatch.
  bool set_mask(std::span<const std::uint8_t> valid) noexcept;
  /// Smooths one plane in place with the current mask. noexcept, allocation-free.
  bool smooth(std::span<float> plane) noexcept;

  std::span<const float> kernel() const noexcept { return kernel_; }  ///< g_{−r..r}
  int radius() const noexcept { return radius_; }

 private:
  // Separable pass of src into dst (horizontal then vertical). With `finish` (a plane), dst is
  // one row of scratch and each finished row is normalised into `finish` where weight > 0.
  void convolve(const float* src, float* dst, float* finish) noexcept;

  std::uint32_t width_ = 0, height_ = 0;
  int radius_ = 0;
  std::vector<float> kernel_;
  std::vector<float> weight_;      // w per pixel
  std::vector<float> normaliser_;  // Σ g·w per pixel
  std::vector<float> weighted_;    // w·v
  std::vector<float> row_pass_;    // horizontal pass
  std::vector<float> result_;      // one row of the vertical pass
};

}  // namespace tofpipe::calibration
