"""Angles and rotations every package uses (no ROS): REP-103 axes, radians."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle_rad):
    """The angle in [-pi, pi) (a float or a numpy array, elementwise)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by yaw_rad about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad))


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Rotation about z (rad, counter-clockwise, in (-pi, pi]) of a unit quaternion (z-y-x)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix of URDF rpy angles (fixed axes x, y, z; rad): parent <- child."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
