"""When can two models' held-out errors be told apart? A paired test over held-out cycles.

Two models forecast the same held-out cycles of the same runs. For each
held-out cycle c, what a model gets wrong within that cycle is the change
of its position error since the cycle's start (the forecast's drift from
earlier cycles taken out, so cycles are nearly independent); the
difference of the two models' mean squares of it, d_c, carries the
tracking noise and the cycle-to-cycle spread of what either model misses.
Model b is worse than model a, as far as the data can tell, when both

* mean(d) > T_CRITICAL standard errors of the mean over cycles. If the two
  models made the same errors, d_c would be tracking noise, independent
  from cycle to cycle; where b's errors grow over the run (a heading that
  drifts), the spread of d_c grows with them, which only makes the test
  more cautious. (A Newey-West estimate, tried first, took such a steady
  growth for correlated noise and could not tell a 58 mm forecast from a
  0.7 mm one over 24 cycles.) And
* b's forecast error above a's, sqrt(RMSE_b^2 - RMSE_a^2) over the held-out
  cycles, is at least MISMATCH_SHARE of the tracking-noise floor: below
  that, the difference is of the size that the model's own approximations
  (integrator, start-up, how the measured state is read at a restart) make,
  and no effect can be singled out on it.

Cycles are weighted by their number of samples. Models that cannot be told
apart from the best are its rivals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .fitting import HeldOut

T_CRITICAL = 3.0        # one-sided, about 0.1 % for a normal statistic
MISMATCH_SHARE = 0.25   # of the noise floor: smaller differences are the model's own


@dataclass(frozen=True)
class PairedTest:
    """b against a over the held-out cycles: positive statistic = b worse."""

    statistic: float
    excess_m: float
    cycles: int

    def worse(self, noise_floor_m: float) -> bool:
        """Whether the data says b is worse than a."""
        return (self.statistic > T_CRITICAL
                and self.excess_m >= MISMATCH_SHARE * noise_floor_m)


def _standard_error(d: np.ndarray) -> float:
    """Standard error of the mean of the cycles' differences, cycles taken as independent."""
    return float(np.std(d, ddof=1) / math.sqrt(d.size))


def paired_test(a: HeldOut, b: HeldOut) -> PairedTest:
    """Test whether model b forecasts the held-out cycles worse than model a."""
    keep = a.whole_cycle
    weights = a.cycle_samples[keep] / a.cycle_samples[keep].mean()
    d = (b.cycle_local_mse_m2 - a.cycle_local_mse_m2)[keep] * weights
    if d.size < 3:
        return PairedTest(0.0, 0.0, d.size)
    se = _standard_error(d)
    mean = float(d.mean())
    statistic = mean / se if se > 0.0 else (math.inf if mean > 0.0 else 0.0)
    excess = math.sqrt(max(b.rmse_m() ** 2 - a.rmse_m() ** 2, 0.0))
    return PairedTest(statistic, excess, d.size)
