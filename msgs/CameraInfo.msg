# Intrinsics, distortion and pose of one camera (pinhole + Brown-Conrady, as OpenCV / ROS
# sensor_msgs/CameraInfo "plumb_bob"). Pixel (u, v) = (fx x/z + cx, fy y/z + cy) before distortion.
version 1

Header header                       # frame_id = the camera's optical frame (REP-103)
uint32 width                        # [px]
uint32 height                       # [px]
float64 fx                          # focal length [px]
float64 fy                          # focal length [px]
float64 cx                          # principal point [px]
float64 cy                          # principal point [px]
float64[5] distortion               # k1, k2, p1, p2, k3 (plumb_bob) [1]
float64[3] position_m               # camera origin in the parent frame [m]
float64[4] orientation_xyzw         # rotation parent <- camera, unit quaternion (x, y, z, w)
char[64] parent_frame_id            # frame the pose is given in, e.g. "base_link"
