# Organised point cloud of one RangeFrame (issue 5 §2), full resolution, in the camera optical
# frame named by header.frame_id (REP-103 optical: z forward, x right, y down) [m].
# point(x, y) = range_m(x, y) · unit ray of pixel (x, y) from the pinhole intrinsics
# (range is the radial distance along the ray, not z). Row-major, prefix-packed planes:
# value(u, v) = array[v * width + u]. No NaN ever: an invalid pixel (valid = 0: no return, or a
# status other than ok / biased / merged_returns) has x = y = z = 0 and confidence 0.
version 1

Header header
uint32 width                               # [px]
uint32 height                              # [px]
float32 fx                                 # intrinsics the rays came from [px]
float32 fy                                 # [px]
float32 cx                                 # [px]
float32 cy                                 # [px]
float32[Limits.MAX_PIXELS] x               # right [m]
float32[Limits.MAX_PIXELS] y               # down [m]
float32[Limits.MAX_PIXELS] z               # forward (optical axis) [m]
float32[Limits.MAX_PIXELS] intensity       # amplitude of the first return [a.u.]
float32[Limits.MAX_PIXELS] confidence      # [0, 1] (RangeFrame.confidence)
uint8[Limits.MAX_PIXELS] valid             # 1: point is a measured return, 0: zeros
