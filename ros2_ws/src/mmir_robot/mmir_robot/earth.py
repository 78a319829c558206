"""The Earth as the robot's sensors see it: gravity and the default magnetic field."""

STANDARD_GRAVITY = 9.80665
"""Standard gravity, m/s^2 (the accelerometer reads +g on z at rest)."""

DEFAULT_MAG_FIELD_T = (0.0, 2.2e-5, -4.2e-5)
"""A mid-latitude northern field in the odom frame, T (ENU: x east, y north, z up)."""
