# Calibrated trigonometric moments b_0..b_m per pixel (seed 000, Sec. 3.1, b_j = int h(phi) e^{ij phi}).
# Planar SoA layout for batch processing: real and imaginary parts in separate arrays, one plane
# per harmonic j, plane stride width * height (prefix-packed):
#   Re b_j(x, y) = moments_re[j * width * height + y * width + x]      (same for moments_im)
# b_0 is real (moments_im of plane 0 is 0).
version 1

const uint8 B0_MEASURED = 0    # b_0 came from a zero-frequency measurement
const uint8 B0_ESTIMATED = 1   # b_0 estimated from sparsity (seed 000, Sec. 4.4)

Header header
uint32 width                   # [px], <= Limits.MAX_WIDTH
uint32 height                  # [px], <= Limits.MAX_HEIGHT
uint32 m                       # number of harmonics b_1..b_m, 1 <= m <= Limits.MAX_ORDER
uint8 b0_source                # B0_MEASURED or B0_ESTIMATED
float64 base_frequency_hz      # frequency of harmonic 1 [Hz]; harmonic j is at j * base
float32[Limits.MAX_MOMENTS * Limits.MAX_PIXELS] moments_re  # Re b_j, planar per j [a.u.]
float32[Limits.MAX_MOMENTS * Limits.MAX_PIXELS] moments_im  # Im b_j, planar per j [a.u.]
uint8[Limits.MAX_PIXELS] status  # core::PixelStatus per pixel (row-major, prefix-packed)
