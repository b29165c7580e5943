# Fixed maximum sizes every payload is laid out for: VGA (640 x 480) at m = 8 harmonics.
# Frames smaller than the maximum use a prefix of each array (see the `width`/`height`/`m` fields).
# This type has only constants; it is not a message (no fields, not in the registry).
version 1

const uint32 MAX_WIDTH = 640                           # [px]
const uint32 MAX_HEIGHT = 480                          # [px]
const uint32 MAX_PIXELS = MAX_WIDTH * MAX_HEIGHT       # 307200 [px]
const uint32 MAX_ORDER = 8                             # largest m (harmonics b_1..b_m)
const uint32 MAX_MOMENTS = MAX_ORDER + 1               # b_0..b_m
const uint32 BUCKETS_PER_FREQUENCY = 4                 # four-bucket (quad) sampling, seed 002 Eq. 3
const uint32 MAX_QUADS = MAX_MOMENTS * BUCKETS_PER_FREQUENCY  # 36 quads: 4 per frequency
const uint32 MAX_RETURNS = 4                           # Dirac returns reported per pixel
const uint32 MAX_DEVICES = 4                           # cameras one capture plan coordinates
const uint32 MAX_FRAMES_PER_PLAN = 4                   # frames per plan cycle
