# Homodyne and orthogonal-heterodyne measurements of one frame for radial velocity (seed 002,
# Eqs. 6-8: velocity from the ratio heterodyne / homodyne). Complex per pixel, planar re/im,
# row-major, prefix-packed (index y * width + x).
version 1

Header header
uint32 width                                  # [px]
uint32 height                                 # [px]
float64 modulation_frequency_hz               # homodyne light/sensor frequency omega / 2 pi [Hz]
float64 heterodyne_offset_hz                  # sensor - light frequency of the heterodyne capture [Hz]
float64 exposure_s                            # exposure of the heterodyne capture [s]
float32[Limits.MAX_PIXELS] homodyne_re        # homodyne correlation, real part [a.u.]
float32[Limits.MAX_PIXELS] homodyne_im        # homodyne correlation, imaginary part [a.u.]
float32[Limits.MAX_PIXELS] heterodyne_re      # orthogonal heterodyne correlation, real [a.u.]
float32[Limits.MAX_PIXELS] heterodyne_im      # orthogonal heterodyne correlation, imag [a.u.]
uint8[Limits.MAX_PIXELS] status               # core::PixelStatus per pixel
