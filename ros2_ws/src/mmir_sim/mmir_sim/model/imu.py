"""What an IMU on the electronics module measures during a simulated run."""

from __future__ import annotations

import numpy as np

from .parameters import STANDARD_GRAVITY


def imu_signals(
    t: np.ndarray,
    pose1: np.ndarray,
    velocity1: np.ndarray,
    lever_arm_m: tuple[float, float] = (0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Specific force (m/s^2) and angular rate (rad/s) in the IMU frame, (n, 3) each.

    pose1 and velocity1 are the electronics module's (x, y, phi) and
    (vx, vy, omega) over time t; lever_arm_m is the IMU's position in that
    module's frame (forward, left). The IMU axes are the module's (x forward,
    y left, z up, REP-103), so a resting IMU reads +g on z. Accelerations are
    central differences of the sampled velocities: the average over two sample
    intervals, like a sensor's anti-alias filter.
    """
    omega = velocity1[:, 2]
    accel = np.gradient(velocity1[:, :2], t, axis=0)
    specific_force = specific_force_at(
        pose1[:, 2], accel, np.gradient(omega, t), omega, lever_arm_m
    )
    angular_rate = np.column_stack([np.zeros_like(omega), np.zeros_like(omega), omega])
    return specific_force, angular_rate


def specific_force_at(phi, accel_xy, alpha, omega, lever_arm_m):
    """Specific force (m/s^2) in the module frame at a point lever_arm_m from its centre.

    phi: heading (rad), accel_xy: the centre's world acceleration (m/s^2, last
    axis x, y), alpha/omega: yaw acceleration and rate (rad/s^2, rad/s). Works
    on scalars or arrays; the result's last axis is x, y, z (z = +g).
    """
    cos, sin = np.cos(phi), np.sin(phi)
    lx, ly = lever_arm_m
    rx = cos * lx - sin * ly
    ry = sin * lx + cos * ly
    ax = accel_xy[..., 0] - alpha * ry - omega**2 * rx
    ay = accel_xy[..., 1] + alpha * rx - omega**2 * ry
    return np.stack(
        [cos * ax + sin * ay, -sin * ax + cos * ay, np.full_like(ax, STANDARD_GRAVITY)], axis=-1
    )
