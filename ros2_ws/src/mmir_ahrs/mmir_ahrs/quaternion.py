"""Unit quaternions (w, x, y, z) as plain float tuples, for the filter's per-sample hot path.

scipy.spatial.transform.Rotation does the same with ~20x the per-call overhead on single
rotations, which a Python node at 200-400 samples/s cannot afford; the tests check these
against scipy.
"""

from __future__ import annotations

import math

from mmir_robot.geometry import yaw_from_quaternion

Quaternion = tuple[float, float, float, float]
Vector = tuple[float, float, float]

IDENTITY: Quaternion = (1.0, 0.0, 0.0, 0.0)


def multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """Hamilton product a * b (apply b, then a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def normalized(q: Quaternion) -> Quaternion:
    """The quaternion scaled to unit norm."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def from_rotation_vector(x: float, y: float, z: float) -> Quaternion:
    """Rotation of |v| rad about v."""
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        return normalized((1.0, 0.5 * x, 0.5 * y, 0.5 * z))
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), x * s, y * s, z * s)


def rotate(q: Quaternion, v: Vector) -> Vector:
    """The vector v rotated by q (body vector -> world vector for a body-to-world q)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 q_vec x v; v' = v + w t + q_vec x t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def rotate_inverse(q: Quaternion, v: Vector) -> Vector:
    """The vector v rotated by the inverse of q (world vector -> body vector)."""
    return rotate((q[0], -q[1], -q[2], -q[3]), v)


def yaw(q: Quaternion) -> float:
    """Yaw of a body-to-world rotation (z-y-x Euler angles), rad in (-pi, pi]."""
    w, x, y, z = q
    return yaw_from_quaternion(x, y, z, w)


def about_z(angle_rad: float) -> Quaternion:
    """Rotation of angle_rad about z."""
    return (math.cos(0.5 * angle_rad), 0.0, 0.0, math.sin(0.5 * angle_rad))
