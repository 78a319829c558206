# Heading (yaw) of the electronics module (base_link) estimated by the AHRS (mmir_ahrs).
#
# yaw_rad is the rotation about the world z axis (up) from the world x axis to the module's
# forward axis, counter-clockwise positive (REP-103), wrapped to [-pi, pi).
# The world frame depends on the reference field:
#   REFERENCE_ENU   - magnetometer-referenced: x = east, y = north, z = up (REP-105 odom
#                     convention for a geo-referenced frame); yaw 0 = facing east, pi/2 =
#                     facing true north (magnetic declination applied).
#   REFERENCE_START - no magnetometer: yaw relative to the heading at start (0 = initial
#                     heading), the same convention as odom of a backend that starts at 0.
uint8 REFERENCE_ENU=0
uint8 REFERENCE_START=1

# Stamp: time of the IMU sample the estimate is for. frame_id: the world frame (odom).
std_msgs/Header header

# Heading, rad, in the frame given by reference.
float64 yaw_rad

# Estimated variance of yaw_rad, rad^2 (grows without bound when no magnetometer corrects it).
float64 yaw_variance_rad2

# Estimated gyro bias about the IMU z axis (up), rad/s; subtracted from the raw rate.
float64 gyro_bias_rad_s

# True when a magnetometer sample corrected yaw recently (within the node's mag timeout).
bool magnetometer_used

# REFERENCE_ENU or REFERENCE_START.
uint8 reference
