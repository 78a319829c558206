"""What a run shows without fitting anything, checked before any effect is fitted.

Three kinematic facts of the model can be read off a run directly:

* module distance: the distance between the module centres is the slider
  extension K(psi). With the crank angle read off the cycle timing (0 at
  each measured full extension, growing evenly through the cycle), the
  measured distance minus K(psi), folded into DISTANCE_BINS crank-angle
  bins, is zero within the noise unless something changes the kinematics:
  play in the slider-crank (crank_backlash; wherever the play sits, it
  bends the curve near the reversals) or a crank that does not turn evenly.
  A chi-square test over the bins decides.
* relative angle: phi1 - phi2 is the servo angle. Where the command has
  been steady for STEADY_S, its mean departure from theta_cmd, per cycle,
  is what a servo offset or gain error gives (servo_misalignment).
* crank rate: the measured cycle lasts one crank turn; the commanded
  frequency integrated over it is 1 for a crank that keeps its command,
  less when the crank slows under load (motor_torque_speed).

A check that finds its quantity at the base model's value (within
CONSISTENT_SE standard errors, or above CONSISTENT_P for the distance, and
for the crank rate within CRANK_TOLERANCE) rules out the effect that would change it, with a line
saying why; in a campaign an effect is ruled out only when every run rules
it out. A check that finds a departure says so, as evidence for the effect.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from ..model.slider_crank import extension_array
from .runs import Run

CONSISTENT_SE = 3.0  # standard errors within which a quantity agrees with the model
CONSISTENT_P = 1e-3  # p-value of the distance's chi-square test below which it departs
DISTANCE_BINS = 24  # crank-angle bins of the module distance check
STEADY_S = 0.5  # the command must have been constant this long (s)
CRANK_TOLERANCE = 0.002  # relative crank-rate error below which the crank keeps its command
MIN_CYCLES = 3


@dataclass(frozen=True)
class CheckResult:
    """One direct check on one run.

    effect: the effect it speaks to; consistent: the quantity agrees with
    the base model (so the effect is ruled out); line: the sentence to print.
    estimate and standard_error in the quantity's unit (m, rad, or 1).
    """

    check: str
    effect: str
    estimate: float
    standard_error: float
    consistent: bool
    line: str

    def as_dict(self) -> dict:
        """The JSON form."""
        return {
            'check': self.check,
            'effect': self.effect,
            'estimate': self.estimate,
            'standard_error': self.standard_error,
            'consistent': self.consistent,
            'line': self.line,
        }


def _mean_se(values: np.ndarray) -> tuple[float, float]:
    return float(np.mean(values)), float(np.std(values, ddof=1) / math.sqrt(values.size))


def distance_check(run: Run) -> CheckResult | None:
    """Measured module distance against K(psi) over the cycle: the slider's play, if any."""
    traj = run.trajectory
    r, l_c = run.params.crank_radius_m, run.params.coupler_length_m
    t = traj.t
    starts = run.cycle_starts
    if starts.size - 1 < MIN_CYCLES:
        return None
    psi = np.full(t.size, np.nan)
    for k in range(starts.size - 1):
        inside = (t >= starts[k]) & (t < starts[k + 1])
        psi[inside] = 2.0 * math.pi * (t[inside] - starts[k]) / (starts[k + 1] - starts[k])
    inside = np.isfinite(psi)
    residual = np.hypot(traj.x1 - traj.x2, traj.y1 - traj.y2)[inside] - extension_array(
        psi[inside], r, l_c
    )
    bins = np.minimum(
        (psi[inside] / (2.0 * math.pi) * DISTANCE_BINS).astype(int), DISTANCE_BINS - 1
    )
    means = np.array([residual[bins == b].mean() for b in range(DISTANCE_BINS)])
    errors = np.array(
        [
            residual[bins == b].std(ddof=1) / math.sqrt(np.sum(bins == b))
            for b in range(DISTANCE_BINS)
        ]
    )
    chi_square = float(np.sum((means / errors) ** 2))
    p_value = float(chi2.sf(chi_square, DISTANCE_BINS))
    consistent = p_value >= CONSISTENT_P
    worst = int(np.argmax(np.abs(means)))
    phase = 360.0 * (worst + 0.5) / DISTANCE_BINS
    found = (
        f'the module distance follows K(psi) within {np.max(np.abs(means)) * 1000:.2f} mm '
        f'(largest at crank angle {phase:.0f} deg; chi-square {chi_square:.0f} over '
        f'{DISTANCE_BINS} phase bins, p = {p_value:.2g})'
    )
    if consistent:
        line = f'crank_backlash ruled out: {found}; play would bend it near the reversals'
    else:
        line = (
            f'{found.replace("follows K(psi) within", "departs from K(psi) by up to")}: '
            'play in the slider-crank, or a crank that does not turn evenly, would do this'
        )
    return CheckResult(
        'module_distance',
        'crank_backlash',
        float(means[worst]),
        float(errors[worst]),
        consistent,
        line,
    )


def relative_angle_check(run: Run) -> CheckResult | None:
    """Measured relative angle against the steady command: a servo error, if any."""
    traj = run.trajectory
    t = traj.t
    dt = float(np.median(np.diff(t)))
    command = traj.theta_cmd
    changed = np.concatenate([[True], np.abs(np.diff(command)) > 1e-9])
    last_change = np.maximum.accumulate(np.where(changed, np.arange(t.size), 0))
    steady = (t - t[last_change]) >= STEADY_S - 0.5 * dt
    rel = traj.phi1 - traj.phi2
    departure = np.angle(np.exp(1j * (rel - command)))
    per_cycle = []
    starts = run.cycle_starts
    for k in range(starts.size - 1):
        keep = steady & (t >= starts[k]) & (t < starts[k + 1])
        if np.count_nonzero(keep) >= 4:
            per_cycle.append(float(np.mean(departure[keep])))
    if len(per_cycle) < MIN_CYCLES:
        return None
    mean, se = _mean_se(np.array(per_cycle))
    consistent = abs(mean) < CONSISTENT_SE * se
    angle = (
        f'{math.degrees(mean):+.3f} +- {math.degrees(se):.3f} deg from the command '
        f'over {len(per_cycle)} steady cycles'
    )
    if consistent:
        line = f'servo_misalignment ruled out: the relative angle phi1 - phi2 is {angle}'
    else:
        line = f'the relative angle phi1 - phi2 is {angle}: the servo does not hold its command'
    return CheckResult('relative_angle', 'servo_misalignment', mean, se, consistent, line)


def crank_rate_check(run: Run) -> CheckResult | None:
    """Measured crank turns against the commanded ones: a crank slowed by its load, if any."""
    traj = run.trajectory
    starts = run.cycle_starts
    if starts.size - 1 < MIN_CYCLES:
        return None
    fine = np.linspace(starts[0], starts[-1], 20 * starts.size)
    turns = np.concatenate(
        [
            [0.0],
            np.cumsum(
                np.diff(fine)
                * 0.5
                * (
                    np.interp(fine[1:], traj.t, traj.crank_hz)
                    + np.interp(fine[:-1], traj.t, traj.crank_hz)
                )
            ),
        ]
    )
    commanded = np.diff(np.interp(starts, fine, turns))
    ratio = 1.0 / commanded - 1.0
    mean, se = _mean_se(ratio)
    consistent = abs(mean) < CONSISTENT_SE * se + CRANK_TOLERANCE
    rate = f'{100 * mean:+.2f} +- {100 * se:.2f} % from its command'
    if consistent:
        line = (
            f'motor_torque_speed ruled out: the crank turns at {rate}; a crank slowed by '
            'its load would lag'
        )
    else:
        line = f'the crank turns at {rate}: it does not keep its commanded rate'
    return CheckResult('crank_rate', 'motor_torque_speed', mean, se, consistent, line)


CHECKS = (distance_check, relative_angle_check, crank_rate_check)


@dataclass
class DirectChecks:
    """The checks of every run of a campaign."""

    per_run: list[list[CheckResult]]

    @property
    def ruled_out(self) -> dict[str, str]:
        """{effect: reason} of the effects every run rules out (the first run's line)."""
        out = {}
        effects = {c.effect for checks in self.per_run for c in checks}
        for effect in sorted(effects):
            results = [c for checks in self.per_run for c in checks if c.effect == effect]
            if len(results) == len(self.per_run) and all(c.consistent for c in results):
                out[effect] = results[0].line
        return out

    def evidence(self) -> list[str]:
        """Lines of the checks that found a departure from the base model."""
        return [c.line for checks in self.per_run for c in checks if not c.consistent]


def check_runs(runs: list[Run]) -> DirectChecks:
    """Run every check on every run."""
    return DirectChecks(
        [[c for c in (check(run) for check in CHECKS) if c is not None] for run in runs]
    )
