# MMIR V1: a linear actuator between the modules, no steering.
# The paper simulates V1 as a slider-crank "of matching stroke" (Section
# 7.2.1.1): the slider_crank block holds that stand-in, see docs/model.md
# for the stroke and frequency reading that Table II's V1 column implies.
format: mmir-robot-v1
name: mmir_v1
description: Miniature Modular Inchworm Robot, first generation (linear actuator)
modules:
  electronics:
    mass_kg: 0.0625         # each module designed at 62.5 g (Section 5)
    length_m: 0.100         # 44 x 44 mm cross-section, 100 mm long (Section 3.1)
    width_m: 0.044
    height_m: 0.044
  motor:
    mass_kg: 0.0625
    length_m: 0.100
    width_m: 0.044
    height_m: 0.044
slider_crank:
  # Table II's V1 column (12.5 mm/s on carpet at 1 Hz, "less than half" of
  # the module speed in Fig. 6) implies about 12.5 mm of travel per cycle,
  # half the 24 mm stroke quoted for Fig. 6: modelled as a 6.25 mm crank.
  crank_radius_m: 0.00625
  coupler_length_m: 0.044   # same stand-in coupler as V2
  max_crank_hz: 1.0         # Fig. 6 runs at 1 Hz, the actuator's limit
# No crank motor: V1's linear actuator (20 mm stroke, 35 N, 25 mm/s no load)
# is driven as a prescribed stroke, so the motor torque-speed effect does
# not apply to it.
dc_motor: null
servo: null                 # V1 has no steering joint
imu:
  frame_id: imu_link
  xyz_m: [0.0, 0.0, 0.015]
  rpy_rad: [0.0, 0.0, 0.0]
  rate_hz: 200.0
camera:
  frame_id: camera_link
  xyz_m: [0.050, 0.0, 0.010]
  rpy_rad: [0.0, 0.0, 0.0]
  width_px: 640
  height_px: 480
  horizontal_fov_deg: 60.0
battery:
  voltage_V: 7.4
  capacity_mAh: 450.0
