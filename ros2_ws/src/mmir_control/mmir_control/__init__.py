"""Closed-loop control of MMIR: slip estimation, gait adaptation, heading hold and go-to-goal.

The estimators and controllers are plain libraries (no ROS): :mod:`mmir_control.slip` (backward
slip per crank cycle from the IMU), :mod:`mmir_control.adaptation` (the crank frequency from the
slip estimates), :mod:`mmir_control.navigation` (heading hold, go-to-goal, operator override).
The nodes (``*_node.py``) only move messages in and out of them.
"""
