"""Keyboard teleoperation of the MMIR inchworm robot."""
