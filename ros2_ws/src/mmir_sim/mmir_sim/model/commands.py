"""Inputs of the model as functions of time: crank frequency and servo command.

A :class:`CommandSchedule` is piecewise linear between its samples and held
constant after the last one. It can be read from any CSV with the columns
``t`` (s), ``crank_hz`` (Hz) and ``theta_cmd`` (rad), which includes every
mmir-trajectory-v1 file, so a measured run's own commands can drive the model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .trajectory import TrajectoryError, read_csv_columns


class CommandError(ValueError):
    """A command schedule is malformed."""


@dataclass(frozen=True)
class CommandSchedule:
    """Crank frequency (Hz) and commanded relative angle (rad) over time (s)."""

    times_s: np.ndarray
    crank_hz: np.ndarray
    theta_rad: np.ndarray

    def __post_init__(self):
        for name in ('times_s', 'crank_hz', 'theta_rad'):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        n = self.times_s.size
        if n == 0 or self.crank_hz.shape != (n,) or self.theta_rad.shape != (n,):
            raise CommandError('commands: times, crank_hz and theta need the same non-zero length')
        for name in ('times_s', 'crank_hz', 'theta_rad'):
            if not np.all(np.isfinite(getattr(self, name))):
                raise CommandError(f'commands: {name} holds a NaN or inf')
        if np.any(np.diff(self.times_s) < 0.0):
            raise CommandError('commands: times must not decrease')
        if np.any(self.crank_hz < 0.0):
            raise CommandError('commands: crank_hz must be >= 0')

    @classmethod
    def constant(cls, crank_hz: float, theta_rad: float = 0.0) -> 'CommandSchedule':
        """The same command for the whole run."""
        return cls(np.array([0.0]), np.array([crank_hz]), np.array([theta_rad]))

    @classmethod
    def from_csv(cls, path: str | Path) -> 'CommandSchedule':
        """Read columns t, crank_hz, theta_cmd from a CSV ('#' lines are comments)."""
        try:
            _, rows = read_csv_columns(path, ('t', 'crank_hz', 'theta_cmd'))
        except TrajectoryError as error:
            raise CommandError(str(error)) from None
        try:
            return cls(rows['t'], rows['crank_hz'], rows['theta_cmd'])
        except CommandError as error:
            raise CommandError(f'{path}: {str(error).removeprefix("commands: ")}') from None

    def at(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Crank frequency and theta command at the given times."""
        return (
            np.interp(t_s, self.times_s, self.crank_hz),
            np.interp(t_s, self.times_s, self.theta_rad),
        )

    def clamped(self, max_crank_hz: float, max_theta_rad: float) -> 'CommandSchedule':
        """The schedule limited to a robot's ranges."""
        return CommandSchedule(
            self.times_s,
            np.clip(self.crank_hz, 0.0, max_crank_hz),
            np.clip(self.theta_rad, -max_theta_rad, max_theta_rad),
        )
