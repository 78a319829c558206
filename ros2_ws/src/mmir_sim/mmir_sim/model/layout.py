"""Index layout of the flat arrays handed to the compiled kernel.

The kernel takes plain float arrays so that it can be compiled once and run
for any parameter set; these names say what each slot holds. SI units.
"""

# ---- scalar parameters: kernel array ``p``
MASS_1 = 0           # inertial mass of the electronics module (kg)
MASS_2 = 1           # inertial mass of the motor module (kg)
INERTIA_1 = 2        # yaw inertia of the electronics module (kg m^2)
INERTIA_2 = 3        # yaw inertia of the motor module (kg m^2)
NORMAL_1 = 4         # normal load on the electronics module (N)
NORMAL_2 = 5         # normal load on the motor module (N)
CRANK_RADIUS = 6     # r (m)
COUPLER_LENGTH = 7   # l (m)
SERVO_RATE = 8       # servo slew-rate limit (rad/s)
THETA_OFFSET = 9     # servo zero offset added to the command (rad)
THETA_GAIN_LEFT = 10   # scale of positive (left) commands
THETA_GAIN_RIGHT = 11  # scale of negative (right) commands
MOTOR_STALL_TORQUE = 12  # stall torque of the crank motor (N m); 0: ideal, prescribed crank
MOTOR_NO_LOAD_SPEED = 13  # no-load speed of the crank motor at full duty (rad/s)
CRANK_INERTIA = 14   # inertia of motor and crank about the crank axis (kg m^2)
BACKLASH_GAP = 15    # total axial play of the slider (m); 0: none
N_PARAMS = 16

# ---- friction contacts: rows of the kernel array ``friction``
# Each module has a longitudinal (L) and a transverse (T) friction component
# acting at its centre, in the module's own frame.
CONTACT_1L = 0
CONTACT_1T = 1
CONTACT_2L = 2
CONTACT_2T = 3
N_CONTACTS = 4
CONTACT_NAMES = ('electronics_longitudinal', 'electronics_transverse',
                 'motor_longitudinal', 'motor_transverse')
# The slider's play, when there is backlash, is a fifth (unilateral) contact.
CONTACT_BACKLASH = 4
MAX_CONTACTS = 5

# ---- friction law: columns of ``friction``. "pos" is sliding in the
# contact's positive direction (forward, or left), "neg" the other way.
MU_STATIC_POS = 0    # static coefficient, positive direction (mu_F or mu_T)
MU_STATIC_NEG = 1    # static coefficient, negative direction (mu_B or mu_T)
MU_KINETIC_POS = 2   # sliding coefficient at high speed, positive direction
MU_KINETIC_NEG = 3   # sliding coefficient at high speed, negative direction
STRIBECK_SPEED = 4   # speed over which sliding friction falls from static to kinetic (m/s)
STRIBECK_EXPONENT = 5  # shape of that fall: 2 Gaussian, large values a step
VISCOUS = 6          # force per sliding speed (N s/m)
DRIFT_POS_PER_S = 7  # relative change per second of the positive-direction coefficients (1/s)
STIFFNESS = 8        # tangential stiffness of the bristles while stuck (N/m); 0: rigid
DRIFT_NEG_PER_S = 9  # relative change per second of the negative-direction coefficients (1/s)
N_FRICTION = 10

# ---- contact modes reported per contact
STICK = 0
SLIDE_POS = 1
SLIDE_NEG = 2
