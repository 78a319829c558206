"""Heading estimation of the MMIR robot: an AHRS filter for its 9-axis IMU (no ROS in the filter).

:class:`~mmir_ahrs.filter.AhrsFilter` fuses gyro, accelerometer and magnetometer samples;
:mod:`mmir_ahrs.calibration` fits the magnetometer's hard-iron offset; the nodes wrap them.
"""
