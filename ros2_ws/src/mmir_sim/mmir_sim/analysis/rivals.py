"""When can two models' held-out errors be told apart? A paired test over held-out cycles.

Two models forecast the same held-out cycles of the same runs (each from the
start of its run, so a small error per cycle adds up; the positions are
measured absolutely, so the tracking noise does not). For each held-out
cycle c, d_c is the difference of the two models' mean squared position
errors over that cycle. Model b is worse than model a, as far as the data
can tell, when both

* mean(d) > T_CRITICAL standard errors of the mean over cycles. If the two
  models forecast alike, d_c is tracking noise times their small
  difference, independent from cycle to cycle; where b drifts away, d_c
  grows cycle after cycle, which the test sees as consistently positive.
  (A Newey-West estimate, which takes that steady growth for correlated
  noise, could not tell a 3 mm forecast from a 0.7 mm one over 12 cycles;
  comparing each cycle's error relative to its start instead threw away
  the drift, where most of the information is.) And
* b's forecast error above a's, sqrt(RMSE_b^2 - RMSE_a^2) over the held-out
  cycles, is at least MISMATCH_SHARE of the tracking-noise floor, and of a's
  own error above that floor: below that, the difference is of the size
  that the model's own approximations (integrator, start-up, how the
  measured state is read at a restart), or what a itself still misses, can
  make, and no effect can be singled out on it.

Cycles are weighted by their number of samples; the samples after a run's
last cycle start count in the RMSE, not in the test. Models that cannot be
told apart from the best are its rivals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .fitting import HeldOut

T_CRITICAL = 3.0  # one-sided, about 0.1 % for a normal statistic
MISMATCH_SHARE = 0.25  # of the noise floor: smaller differences are the model's own


@dataclass(frozen=True)
class PairedTest:
    """b against a over the held-out cycles: positive statistic = b worse."""

    statistic: float
    excess_m: float  # b's forecast error above a's (m)
    margin_m: float  # the excess below which no difference is claimed (m)
    cycles: int

    @property
    def worse(self) -> bool:
        """Whether the data says b is worse than a."""
        return self.statistic > T_CRITICAL and self.excess_m >= self.margin_m


def _standard_error(d: np.ndarray) -> float:
    """Standard error of the mean of the cycles' differences, cycles taken as independent."""
    return float(np.std(d, ddof=1) / math.sqrt(d.size))


def paired_test(a: HeldOut, b: HeldOut, noise_floor_m: float) -> PairedTest:
    """Test whether model b forecasts the held-out cycles worse than model a.

    noise_floor_m: the tracking-noise floor of the position RMSE (m).
    """
    keep = a.whole_cycle
    weights = a.cycle_samples[keep] / a.cycle_samples[keep].mean()
    d = (b.cycle_mse_m2 - a.cycle_mse_m2)[keep] * weights
    if d.size < 3:
        return PairedTest(0.0, 0.0, math.inf, d.size)
    se = _standard_error(d)
    mean = float(d.mean())
    statistic = mean / se if se > 0.0 else (math.inf if mean > 0.0 else 0.0)
    excess = math.sqrt(max(b.rmse_m() ** 2 - a.rmse_m() ** 2, 0.0))
    misfit = math.sqrt(max(a.rmse_m() ** 2 - noise_floor_m**2, 0.0))
    return PairedTest(statistic, excess, MISMATCH_SHARE * max(noise_floor_m, misfit), d.size)
