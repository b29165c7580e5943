# Multipath-corrected range and what comes with it, per pixel (seed 000, Secs. 5.1-5.3).
# All images row-major, prefix-packed: value(x, y) = array[y * width + x]; per-return arrays are
# planar per return k: returns_range_m[k * width * height + y * width + x].
version 2

const uint8 METHOD_FOUR_BUCKET = 0   # homodyne four-bucket phase (seed 002, Eqs. 1-5)
const uint8 METHOD_PISARENKO = 1     # Pisarenko estimate, K Dirac returns (seed 000, Sec. 3.3)
const uint8 METHOD_MESE = 2          # maximum entropy spectral estimate (seed 000, Eq. 2)
const uint8 METHOD_TWO_FREQUENCY = 3  # two-frequency phase unwrapping (core/baselines.hpp)
const uint8 METHOD_TWO_DIRAC = 4     # closed-form two-Dirac fit from b_1..b_4 (core/baselines.hpp)
const uint8 METHOD_ADAPTIVE = 5      # per pixel: single / sparse / diffuse model (core/model_selection.hpp)

Header header
uint32 width                                        # [px]
uint32 height                                       # [px]
uint32 max_returns                                  # planes of the returns_* arrays in use
uint8 method                                        # METHOD_*
float64 base_frequency_hz                           # [Hz]
float32 unambiguous_range_m                         # c / (2 f_base) [m]
float32[Limits.MAX_PIXELS] range_m                  # range of the first return [m]
float32[Limits.MAX_PIXELS] amplitude                # amplitude of the first return [a.u.]
float32[Limits.MAX_PIXELS] direct                   # direct (first-return) component [a.u.]
float32[Limits.MAX_PIXELS] indirect                 # indirect (global) component [a.u.]
float32[Limits.MAX_PIXELS] confidence               # [0, 1]
float32[Limits.MAX_PIXELS] range_lower_m            # Karlsson-Georgiou lower bound (Sec. 5.2) [m]
float32[Limits.MAX_PIXELS] range_upper_m            # Karlsson-Georgiou upper bound [m]
uint8[Limits.MAX_PIXELS] return_count               # returns found per pixel (may exceed max_returns: the planes hold the first ones)
float32[Limits.MAX_RETURNS * Limits.MAX_PIXELS] returns_range_m  # range per return [m]
float32[Limits.MAX_RETURNS * Limits.MAX_PIXELS] returns_weight   # weight per return [a.u.]
uint8[Limits.MAX_PIXELS] status                     # core::PixelStatus per pixel
