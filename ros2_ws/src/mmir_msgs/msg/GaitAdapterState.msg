# State of the MMIR gait adapter (mmir_control gait_adapter): the crank frequency it chose and why.

uint8 TARGET_MAX_SPEED=0    # maximise forward speed (distance per cycle times frequency)
uint8 TARGET_EFFICIENCY=1   # maximise distance per crank cycle (the fastest frequency that keeps it)

uint8 WAITING=0     # the operator's command is a stop (or absent): nothing to adapt
uint8 SEARCHING=1   # trying crank frequencies
uint8 SETTLED=2     # holding the best frequency found; watching for a change of the floor

# Stamp: the slip estimate the decision was made on. frame_id unused.
std_msgs/Header header

uint8 target
uint8 phase

# The crank frequency commanded, Hz, and the most the operator allows (its crank_hz), Hz.
float64 crank_hz
float64 ceiling_hz

# The objective measured at the commanded frequency (m per cycle for efficiency, m/s for max
# speed; NaN before a measurement) and the best measured so far, with its frequency.
float64 objective
float64 best_objective
float64 best_crank_hz

# Frequencies tried in this search.
uint16 probes

# One line: what the adapter is doing (the frequency it tries next and why).
string reason
