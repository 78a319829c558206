# MMIR V2: slider-crank drive and a servo between the modules.
# Numbers from Saab et al. (Sections 4, 5, 7) unless a comment says otherwise.
format: mmir-robot-v1
name: mmir_v2
description: Miniature Modular Inchworm Robot, second generation
modules:
  # Body 1, the front module: battery, MCU, IMU, camera, servo.
  electronics:
    mass_kg: 0.195          # each module designed at 195 g (Section 5)
    length_m: 0.100         # 200 mm robot length over two modules
    width_m: 0.076          # 48 x 76 mm cross-section (Section 4.1)
    height_m: 0.048
  # Body 2, the rear module: DC motor and slider-crank.
  motor:
    mass_kg: 0.195
    length_m: 0.100
    width_m: 0.076
    height_m: 0.048
slider_crank:
  crank_radius_m: 0.012     # 24 mm stroke (Section 7.2.1.2)
  # Not given in the paper. Chosen by the coupler scan in docs/model.md:
  # with one geometry for all six surfaces, 43-46 mm is the only window in
  # which Table II's simulated V2 column is matched within 20 % everywhere
  # (and within 10 % on tiles, polished wood and carpet); 44 mm sits in its
  # middle, and fits in a 100 mm module. Trajectory files may override it.
  coupler_length_m: 0.044
  max_crank_hz: 6.0         # maximum oscillation frequency (Section 7.2.2)
dc_motor:
  stall_torque_N_m: 0.176   # 176 N mm (Section 4.2)
  no_load_speed_rpm: 450.0
servo:
  torque_N_m: 0.157         # 157 N mm (Section 4.2)
  max_speed_deg_s: 460.0
  # Not given in the paper: the Fig. 9 experiments use up to 30 deg; the
  # modules' 76 mm width limits the relative angle well before 45 deg.
  max_angle_deg: 45.0
imu:
  # 9-axis IMU on the electronics module, read over I2C at 200 Hz
  # (Section 4.2). Its position on the board is not given: placed at the
  # module centre, on top of the electronics board.
  frame_id: imu_link
  xyz_m: [0.0, 0.0, 0.015]
  rpy_rad: [0.0, 0.0, 0.0]
  rate_hz: 200.0
camera:
  # VGA camera for still images over Wi-Fi (Section 4.2), looking forward
  # from the front face of the electronics module.
  frame_id: camera_link
  xyz_m: [0.050, 0.0, 0.010]
  rpy_rad: [0.0, 0.0, 0.0]
  width_px: 640
  height_px: 480
  horizontal_fov_deg: 60.0   # not given in the paper; a typical module lens
battery:
  voltage_V: 7.4
  capacity_mAh: 450.0
