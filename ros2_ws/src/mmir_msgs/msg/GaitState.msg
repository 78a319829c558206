# Gait state of the MMIR inchworm robot: crank, slider and servo, each module's contact state.

# Module contact states (module1_contact, module2_contact).
uint8 STICK=0
uint8 SLIP_FORWARD=1
uint8 SLIP_BACKWARD=2
uint8 SLIP_SIDEWAYS=3

# Stamp: time of the state. frame_id: base_link.
std_msgs/Header header

# Crank angle, rad, in [0, 2*pi); 0 = full extension of the slider.
float64 crank_angle_rad

# Actual crank frequency, Hz.
float64 crank_hz

# Slider extension: distance between the two module centres, m.
float64 slider_extension_m

# Actual servo angle (relative angle between the modules), rad; positive = left.
float64 servo_angle_rad

# Commanded relative angle currently applied, rad; positive = left.
float64 theta_cmd_rad

# Contact state of module 1 (electronics module) and module 2 (motor module): STICK..SLIP_SIDEWAYS.
uint8 module1_contact
uint8 module2_contact

# Longitudinal friction force on each module along its own forward axis, N;
# index 0 = module 1 (electronics), 1 = module 2 (motor); positive = pushing forward.
float64[2] friction_force_n
