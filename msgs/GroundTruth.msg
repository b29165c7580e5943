# Exact answers the simulator knows for one frame (header.sequence matches the RawFrame it
# rendered). Row-major, prefix-packed.
version 1

Header header
uint32 width                                  # [px]
uint32 height                                 # [px]
uint32 return_count_max                       # planes of returns_* in use
float32[Limits.MAX_PIXELS] range_m            # true range of the first (direct) return [m]
float32[Limits.MAX_PIXELS] velocity_mps       # true radial velocity [m/s]
float32[Limits.MAX_PIXELS] direct             # true direct component [a.u.]
float32[Limits.MAX_PIXELS] indirect           # true indirect (global) component [a.u.]
uint8[Limits.MAX_PIXELS] return_count         # true number of returns
float32[Limits.MAX_RETURNS * Limits.MAX_PIXELS] returns_range_m  # range per return [m]
float32[Limits.MAX_RETURNS * Limits.MAX_PIXELS] returns_weight   # weight per return [a.u.]
