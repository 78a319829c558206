"""Which samples of the IMU-rate stream feed each slower topic, on both backends.

A topic at rate f takes the first sample at or after each boundary of a grid of period
1/f that starts at the first sample. The grid restarts at the first sample after
``reset()`` (a new MCU session), when the sample time goes backwards (an MCU whose clock
restarted) and after falling behind by more than a period (no burst to catch up).
"""

from __future__ import annotations

import math

TOLERANCE_S = 1e-9  # sample times are sums of floats: a sample this close to a boundary is on it


class RateDivider:
    """Says which samples fall due for a topic at rate_hz (<= the sample rate; 0 = never)."""

    def __init__(self, rate_hz: float):
        self.period_s = 1.0 / rate_hz if rate_hz > 0.0 else math.inf
        self.reset()

    def reset(self) -> None:
        """Restart the grid at the next sample."""
        self._next_s: float | None = None
        self._last_s = -math.inf

    def due(self, t_s: float) -> bool:
        """True for the sample at time t_s (s) if the topic takes it."""
        if self.period_s == math.inf:
            return False
        if self._next_s is None or t_s < self._last_s:
            self._next_s = t_s
        self._last_s = t_s
        if t_s + TOLERANCE_S < self._next_s:
            return False
        self._next_s += self.period_s
        if self._next_s <= t_s:  # fell behind: restart the grid from this sample
            self._next_s = t_s + self.period_s
        return True


class RateSchedule:
    """One divider per named topic group: ``due(t_s)`` gives the names that take the sample."""

    def __init__(self, rates_hz: dict[str, float]):
        self._dividers = {name: RateDivider(rate) for name, rate in rates_hz.items()}

    def reset(self) -> None:
        """Restart every grid at the next sample (a new session of the sample source)."""
        for divider in self._dividers.values():
            divider.reset()

    def due(self, t_s: float) -> frozenset[str]:
        """The names whose topics take the sample at t_s (every divider sees every sample)."""
        return frozenset(name for name, d in self._dividers.items() if d.due(t_s))
