"""Summary numbers of a run: forward velocity (along x or the path), peak speeds, back slip."""

from __future__ import annotations

import math

import numpy as np


def average_forward_velocity(
    t: np.ndarray, x1: np.ndarray, x2: np.ndarray, crank_hz: np.ndarray, skip_s: float = 1.0
) -> float:
    """Average forward velocity of the robot (m/s) over whole crank cycles.

    The robot's position is the midpoint of the two module centres along the
    world x axis (the initial forward direction). The window starts after
    skip_s seconds of start-up and spans as many whole cycles of the median
    commanded frequency as fit, so the answer does not depend on where in a
    cycle the run stops. This is how the paper's Table II speeds are compared.
    """
    centre = 0.5 * (np.asarray(x1) + np.asarray(x2))
    start = min(skip_s, 0.5 * t[-1])
    running = crank_hz[t >= start]
    frequency = float(np.median(running)) if running.size else 0.0
    span = t[-1] - start
    if frequency > 0.0 and span * frequency >= 1.0:
        span = np.floor(span * frequency) / frequency
    if span <= 0.0:
        return 0.0
    end = start + span
    return float((np.interp(end, t, centre) - np.interp(start, t, centre)) / span)


def average_path_velocity(
    t: np.ndarray, poses: np.ndarray, crank_hz: np.ndarray, skip_s: float = 1.0
) -> float:
    """Average forward velocity (m/s) along the robot's own heading, over whole crank cycles.

    poses: (n, 6) x1, y1, phi1, x2, y2, phi2. The midpoint's motion is projected, step by
    step, on the line from the motor to the electronics module, so a run that curves (a
    servo offset, a turn) still counts its forward progress; on a straight run this is
    average_forward_velocity.
    """
    x1, y1, x2, y2 = poses[:, 0], poses[:, 1], poses[:, 3], poses[:, 4]
    mid_x, mid_y = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    heading = np.arctan2(y1 - y2, x1 - x2)
    step = np.cos(heading[:-1]) * np.diff(mid_x) + np.sin(heading[:-1]) * np.diff(mid_y)
    travelled = np.concatenate([[0.0], np.cumsum(step)])
    return average_forward_velocity(t, travelled, travelled, crank_hz, skip_s)


def peak_module_speed(velocities: np.ndarray, t: np.ndarray, skip_s: float = 1.0) -> float:
    """Largest forward speed of either module after start-up (m/s)."""
    keep = t >= min(skip_s, 0.5 * t[-1])
    return float(max(velocities[keep, 0].max(), velocities[keep, 3].max()))


def back_slip_percent(
    velocities: np.ndarray, t: np.ndarray, skip_s: float = 1.0
) -> tuple[float, float]:
    """Each module's backward speed peak as % of its forward peak after start-up.

    (electronics, motor): the paper's slip measure (Section 7.2.1.1), from the
    modules' x velocities; NaN for a module that never moves forward.
    """
    keep = t >= min(skip_s, 0.5 * t[-1])
    out = []
    for column in (0, 3):
        v = velocities[keep, column]
        forward = float(v.max())
        out.append(100.0 * max(-float(v.min()), 0.0) / forward if forward > 0.0 else math.nan)
    return out[0], out[1]
