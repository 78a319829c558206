"""The model's own speed-frequency curve, to turn a speed request into a crank frequency."""

from __future__ import annotations

import numpy as np

from .commands import CommandSchedule
from .effects import Effect
from .metrics import average_forward_velocity
from .parameters import ModelParameters
from .simulate import simulate


class SpeedFrequencyMap:
    """Average forward speed (m/s) against crank frequency (Hz), and its inverse.

    Built by simulating straight runs at n_points frequencies from 0 to the
    robot's maximum; the inverse is the lowest frequency reaching the speed
    (the curve can flatten or fall at high frequency, where slip grows).
    """

    def __init__(self, params: ModelParameters, effects: tuple[Effect, ...] | list = (),
                 n_points: int = 13, run_s: float = 4.0):
        self.frequencies_hz = np.linspace(0.0, params.max_crank_hz, n_points)
        speeds = [0.0]
        for f in self.frequencies_hz[1:]:
            run = simulate(params, CommandSchedule.constant(float(f)), run_s, effects=effects)
            speeds.append(average_forward_velocity(run.t, run.poses[:, 0], run.poses[:, 3],
                                                   np.full(run.t.size, f)))
        self.speeds_m_s = np.maximum.accumulate(np.maximum(np.array(speeds), 0.0))

    @property
    def max_speed_m_s(self) -> float:
        """Fastest average speed the robot reaches on this surface (m/s)."""
        return float(self.speeds_m_s[-1])

    def frequency_for(self, speed_m_s: float) -> float:
        """Crank frequency (Hz) giving this average forward speed; clamped to the range."""
        speed = min(max(speed_m_s, 0.0), self.max_speed_m_s)
        rising = np.concatenate([[True], np.diff(self.speeds_m_s) > 0.0])
        return float(np.interp(speed, self.speeds_m_s[rising], self.frequencies_hz[rising]))

    def speed_for(self, crank_hz: float) -> float:
        """Average forward speed (m/s) at a crank frequency."""
        return float(np.interp(crank_hz, self.frequencies_hz, self.speeds_m_s))
