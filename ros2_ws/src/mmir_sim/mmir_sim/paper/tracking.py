"""Section 7.2's tracking errors, slip and peak speeds beside the model with a 45/55 mass split.

The paper gives, for V2 on carpet at 2 and 6 Hz, the mean and spread of
its simulation-minus-tracker errors, each module's slip peak and the peak
module speed, and says the slip difference was reproduced with 45 % of the
mass on the front module. Without its measured trajectories only what the
model itself says about those figures can be computed: here.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..model import (
    CommandSchedule,
    ModelParameters,
    average_forward_velocity,
    back_slip_percent,
    create_effect,
    simulate,
)
from ..model.effects import effect_class
from .numbers import MASS_SPLIT_PAPER, PAPER_SLIP_PERCENT, PAPER_TRACKING

ROBOT = 'mmir_v2'
TRACKING_WINDOW_S = 2.0  # Figs. 7-8 span about two seconds


def _run(crank_hz: float, effects, duration_s: float):
    return simulate(
        ModelParameters.load(ROBOT, 'carpet'),
        CommandSchedule.constant(crank_hz),
        duration_s,
        effects=effects,
    )


def _average_speed_mm_s(run, crank_hz: float) -> float:
    return 1000.0 * average_forward_velocity(
        run.t, run.poses[:, 0], run.poses[:, 3], np.full(run.t.size, crank_hz)
    )


def tracking_error(
    sim, reference, window_s: float = TRACKING_WINDOW_S
) -> tuple[tuple[float, float], tuple[float, float]]:
    """(mean, std) of sim minus reference over both modules: position (mm), velocity (mm/s).

    Forward (x) positions and velocities, samples in [0, window_s].
    """
    keep = sim.t <= window_s + 1e-9
    dx = np.concatenate([sim.poses[keep, c] - reference.poses[keep, c] for c in (0, 3)])
    dv = np.concatenate([sim.velocities[keep, c] - reference.velocities[keep, c] for c in (0, 3)])
    return ((1000.0 * dx.mean(), 1000.0 * dx.std()), (1000.0 * dv.mean(), 1000.0 * dv.std()))


def shift_spread(
    run, shift_s: float, window_s: float = TRACKING_WINDOW_S, skip_s: float = 1.0
) -> tuple[float, float]:
    """Std of position (mm) and velocity (mm/s) differences between a run and itself shifted.

    Over both modules and a window of window_s after skip_s: the spread a pure
    timing mismatch of shift_s between a model and a measurement would give.
    """
    t = run.t[(run.t >= skip_s) & (run.t <= skip_s + window_s)]
    dx, dv = [], []
    for c in (0, 3):
        dx.append(
            np.interp(t + shift_s, run.t, run.poses[:, c]) - np.interp(t, run.t, run.poses[:, c])
        )
        dv.append(
            np.interp(t + shift_s, run.t, run.velocities[:, c])
            - np.interp(t, run.t, run.velocities[:, c])
        )
    return 1000.0 * float(np.concatenate(dx).std()), 1000.0 * float(np.concatenate(dv).std())


def shift_for_velocity_spread(run, target_mm_s: float, crank_hz: float) -> float:
    """The smallest timing mismatch (s) whose velocity spread reaches target_mm_s, or NaN."""
    period = 1.0 / crank_hz
    shifts = np.linspace(0.0, 0.5 * period, 101)
    spreads = np.array([shift_spread(run, s)[1] for s in shifts]) - target_mm_s
    above = np.nonzero(spreads >= 0.0)[0]
    if not above.size or above[0] == 0:
        return math.nan
    i = above[0]
    return brentq(lambda s: shift_spread(run, s)[1] - target_mm_s, shifts[i - 1], shifts[i])


def slip_matching_split(crank_hz: float = 6.0) -> tuple[float, tuple[float, float]]:
    """The front mass fraction whose slip peaks best match the paper's, and those peaks (%).

    Least squares on the two modules' slip peaks (% of forward peak) on
    carpet, over mass_split's bounds: a grid, then a bounded scalar search.
    """
    target = np.array(PAPER_SLIP_PERCENT[crank_hz])
    bounds = next(p for p in effect_class('mass_split').parameters)

    def slips(fraction):
        run = _run(
            crank_hz,
            [create_effect('mass_split', front_fraction=fraction)],
            TRACKING_WINDOW_S + 2.0,
        )
        return np.array(back_slip_percent(run.velocities, run.t))

    def cost(fraction):
        return float(np.sum((slips(fraction) - target) ** 2))

    fractions = np.linspace(bounds.lower, bounds.upper, 41)
    best = int(np.argmin([cost(f) for f in fractions]))
    low, high = fractions[max(best - 1, 0)], fractions[min(best + 1, fractions.size - 1)]
    found = minimize_scalar(cost, bounds=(low, high), method='bounded', options={'xatol': 1e-4})
    fraction = float(found.x) if found.fun <= cost(fractions[best]) else float(fractions[best])
    peaks = slips(fraction)
    return fraction, (float(peaks[0]), float(peaks[1]))


def tracking_comparison(crank_hz: float) -> dict:
    """What the model says about Section 7.2's tracking figures at one crank frequency."""
    duration = TRACKING_WINDOW_S + 2.0
    even = _run(crank_hz, [], duration)
    split = _run(
        crank_hz, [create_effect('mass_split', front_fraction=MASS_SPLIT_PAPER)], duration
    )
    paper = PAPER_TRACKING[crank_hz]
    shift = shift_for_velocity_spread(split, paper['velocity_mm_s'][1], crank_hz)
    shifted = shift_spread(split, shift) if math.isfinite(shift) else (math.nan, math.nan)
    return {
        'crank_hz': crank_hz,
        'speed_even_mm_s': _average_speed_mm_s(even, crank_hz),
        'speed_split_mm_s': _average_speed_mm_s(split, crank_hz),
        'peak_even_mm_s': 1000.0 * float(np.max(even.velocities[even.t >= 1.0][:, [0, 3]])),
        'peak_split_mm_s': 1000.0 * float(np.max(split.velocities[split.t >= 1.0][:, [0, 3]])),
        'slip_even': back_slip_percent(even.velocities, even.t),
        'slip_split': back_slip_percent(split.velocities, split.t),
        'split_vs_even': tracking_error(split, even),
        'shift_s': shift,
        'shift_position_spread_mm': shifted[0],
        'paper': paper,
    }


def tracking_task(item: tuple):
    """A task: ('compare', hz): tracking_comparison(hz); ('split', hz): slip_matching_split(hz)."""
    kind, crank_hz = item
    return tracking_comparison(crank_hz) if kind == 'compare' else slip_matching_split(crank_hz)
