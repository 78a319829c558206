"""Trajectories as the model uses them: the mmir-trajectory-v1 format, and tracking noise.

The format has its home in :mod:`mmir_robot.trajectory` (the bag reader needs it without
the model); the model's API carries its names on, and adds simulated tracker noise.
"""

from __future__ import annotations

import numpy as np

from mmir_robot.trajectory import (  # noqa: F401 - the model's API
    COLUMNS,
    FORMAT,
    LIMITS,
    NUMERIC_METADATA,
    ImuSeries,
    Trajectory,
    TrajectoryError,
    read_csv_columns,
    read_trajectory_csv,
    write_trajectory_csv,
)


def add_tracking_noise(
    trajectory: Trajectory, noise_m: float, noise_rad: float, seed: int
) -> None:
    """Add Gaussian tracker noise in place: noise_m (m) on x, y; noise_rad (rad) on phi."""
    rng = np.random.default_rng(seed)
    for name in ('x1', 'y1', 'x2', 'y2'):
        column = getattr(trajectory, name)
        column += rng.normal(0.0, noise_m, column.size)
    for name in ('phi1', 'phi2'):
        column = getattr(trajectory, name)
        column += rng.normal(0.0, noise_rad, column.size)
