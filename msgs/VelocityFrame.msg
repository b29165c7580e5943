# Radial (Doppler) velocity per pixel (seed 002, Eqs. 6-8). Row-major, prefix-packed.
# Positive velocity = moving away from the camera.
version 1

Header header
uint32 width                                  # [px]
uint32 height                                 # [px]
float32 max_unambiguous_velocity_mps          # |v| beyond this is flagged ambiguous [m/s]
float32[Limits.MAX_PIXELS] velocity_mps       # radial velocity [m/s]
float32[Limits.MAX_PIXELS] confidence         # [0, 1]
uint8[Limits.MAX_PIXELS] status               # core::PixelStatus per pixel
