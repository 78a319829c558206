"""The contract both MMIR backends keep, below the simulator and the hardware driver.

``sim_node`` (mmir_sim) and ``driver_node`` (mmir_driver) build on this package and neither
knows the other, as ros2_control keeps its mock and real hardware behind one interface:

- :mod:`mmir_robot.topics`: the topic set, its message types, frames and QoS;
- :mod:`mmir_robot.odometry`: ``odom`` from crank cycles and the gyro;
- :mod:`mmir_robot.curves` and :mod:`mmir_robot.commanding`: gait_command and cmd_vel to
  crank frequency and relative angle, from the robot's command curve tables; the command
  timeout; :mod:`mmir_robot.command_input`: the two command subscriptions;
- :mod:`mmir_robot.rates`: which samples feed the slower topics;
- :mod:`mmir_robot.settings`: the parameters both backends declare;
- :mod:`mmir_robot.slider_crank`, :mod:`mmir_robot.geometry`, :mod:`mmir_robot.earth`:
  kinematics, angles and rotations, gravity and the default magnetic field;
- :mod:`mmir_robot.trajectory`: the mmir-trajectory-v1 run format (bags, CSV, analysis).

rclpy, the message packages, numpy and mmir_description only: a computer that drives the
real robot installs no simulator. Modules other than ``topics`` and ``command_input`` import
no ROS.
"""
