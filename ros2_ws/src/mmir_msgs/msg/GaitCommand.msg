# Gait command for the MMIR inchworm robot: crank frequency and relative module angle.

# Stamp: time the command was issued. frame_id unused (empty).
std_msgs/Header header

# Crank frequency, Hz (revolutions of the slider crank per second), >= 0.
float64 crank_hz

# Commanded relative angle between the modules (servo), rad; positive turns left.
float64 theta_rad

# false: stop the crank (the servo holds its last angle); true: run the gait.
bool enable
