# Exact answers the simulator knows for one frame (header.sequence matches the RawFrame it
# rendered). Row-major, prefix-packed.
version 1

Header header
uint32 width                                  # [px]
uint32 height                                 # [px]
uint32 return_count_max                       # planes of returns_* in use
float32[Limits.MAX_PIXELS] range_m            # true range of the first (direct) return [m]
float32[Limits.MAX_PIXELS] velocity_mps       # true radial velocity (m/s), > 0 approaching (core/doppler.hpp)
float32[Limits.MAX_PIXELS] direct             # true direct component [b_0 units: what a calibrated b_0 reads]
float32[Limits.MAX_PIXELS] indirect           # true indirect (global) component [b_0 units]
uint8[Limits.MAX_PIXELS] return_count         # true number of returns
float32[Limits.MAX_RETURNS * Limits.MAX_PIXELS] returns_range_m  # range per return [m]
float32[Limits.MAX_RETURNS * Limits.MAX_PIXELS] returns_weight   # weight per return [b_0 units], strongest MAX_RETURNS by path order
