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
  /// sigma_px > 0 (and ≤ 16). Allocates the kernel and scratch: row-pass storage for `slots`
  /// planes smoothed with one mask and one row of scratch for each of `bands` concurrent callers
  /// of the banded passes below. Throws std::invalid_argument.
  void prepare(std::uint32_t width, std::uint32_t height, float sigma_px, std::uint32_t slots = 1,
               std::uint32_t bands = 1);

  /// Sets the validity mask (1 = valid) and computes the normalisation Σ g·w. noexcept.
  /// Returns false for a size mismatch.
  bool set_mask(std::span<const std::uint8_t> valid) noexcept;
  /// Smooths one plane in place with the current mask (slot 0). noexcept, allocation-free.
  bool smooth(std::span<float> plane) noexcept;

  // The same smoothing in row bands (the calibration node's BandPool), for a caller that knows
  // the prepared sizes (no checks: rows y0 < y1 ≤ height, slot < slots, band < bands, planes and
  // mask of width × height). The passes of one band may run concurrently with another band's
  // same pass; every row's sums are the same whatever the split, so the result is the same bit
  // for bit as set_mask + smooth.
  // Pass 1, rows [y0, y1) only: the weights w of the mask and the horizontal pass of w (mask_rows
  // first), and of w·v of a plane into its slot (plane_rows).
  void mask_rows(const std::uint8_t* valid, std::uint32_t y0, std::uint32_t y1) noexcept;
  void plane_rows(std::uint32_t slot, const float* plane, std::uint32_t y0, std::uint32_t y1,
                  std::uint32_t band) noexcept;
  // Pass 2, once pass 1 of every band is done (it reads the horizontal passes of rows
  // y0 − r .. y1 − 1 + r): the normalisation Σ g·w of rows [y0, y1) (normaliser_rows first), and
  // the vertical pass of a slot normalised into those rows of the plane (finish_rows).
  void normaliser_rows(std::uint32_t y0, std::uint32_t y1) noexcept;
  void finish_rows(std::uint32_t slot, float* plane, std::uint32_t y0, std::uint32_t y1,
                   std::uint32_t band) noexcept;

  std::span<const float> kernel() const noexcept { return kernel_; }  ///< g_{−r..r}
  int radius() const noexcept { return radius_; }

 private:
  // Horizontal pass of one row (width values) into `out`.
  void horizontal(const float* in, float* out) const noexcept;
  // Vertical pass of row y of the row-pass plane `pass` into `out` (one row).
  void vertical(const float* pass, int y, float* out) const noexcept;

  std::uint32_t width_ = 0, height_ = 0, slots_ = 0, bands_ = 0;
  int radius_ = 0;
  std::vector<float> kernel_;
  std::vector<float> weight_;      // w per pixel
  std::vector<float> normaliser_;  // Σ g·w per pixel
  std::vector<float> mask_pass_;   // horizontal pass of w
  std::vector<float> row_pass_;    // horizontal pass of w·v, one plane per slot
  std::vector<float> scratch_;     // one row per band (w·v of pass 1, the vertical pass of 2)
};

}  // namespace tofpipe::calibration
