# Raw correlation images of one frame, as the capture node (or the sim) reads them off the sensor.
# One quad = one exposure at one light/sensor frequency pair and one phase offset (seed 002,
# Sec. 3: four quads at 0, 90, 180, 270 degrees give one homodyne measurement, Eqs. 1-5).
# Quad q's image is quad_images[q * width * height + y * width + x] (planar, prefix-packed).
version 1

Header header                                    # sequence, capture stamp, sensor id, plan id
uint32 width                                     # [px], <= Limits.MAX_WIDTH
uint32 height                                    # [px], <= Limits.MAX_HEIGHT
uint32 quad_count                                # valid entries of quads, <= Limits.MAX_QUADS
uint32 saturation_level                          # raw value at full well / ADC maximum [DN]
QuadSettings[Limits.MAX_QUADS] quads             # per-quad modulation and exposure
uint16[Limits.MAX_QUADS * Limits.MAX_PIXELS] quad_images  # raw bucket values [DN]
