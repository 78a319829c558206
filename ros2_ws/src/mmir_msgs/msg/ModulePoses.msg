# Ground-truth planar poses of both modules; one message = one row of an
# mmir-trajectory-v1 CSV file (t is header.stamp).

# Stamp: simulation time of the sample. frame_id: odom.
std_msgs/Header header

# Electronics module (module 1) centre: x, m; y, m; heading phi, rad (CCW from odom x).
float64 x1
float64 y1
float64 phi1

# Motor module (module 2) centre: x, m; y, m; heading phi, rad (CCW from odom x).
float64 x2
float64 y2
float64 phi2

# Crank frequency applied at this sample, Hz.
float64 crank_hz

# Commanded relative angle applied at this sample, rad; positive = left.
float64 theta_cmd_rad
