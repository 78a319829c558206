"""Fit catalogue effects to the paper's measured speeds and write the comparison.

    ros2 run mmir_sim paper_effects --out docs/effects_vs_paper.md

Table II's experimental V2 column (6 Hz, six surfaces) is the only measured
speed data the paper gives. For each catalogue effect (and a few pairs) one
parameter set, shared by all six surfaces, is fitted so the model's average
forward velocity best matches that column; leave-one-surface-out fits score
each candidate on a surface it did not see, beside the paper's own model
accuracy computed from Table II's two columns. A last section relates
Section 7.2's tracking errors to the model with the paper's 45/55 mass split.
Every number in the page is computed here.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, least_squares, minimize_scalar

from .model import (
    CommandSchedule,
    ModelParameters,
    average_forward_velocity,
    create_effect,
    effect_names,
    simulate,
)
from .model.effects import EffectParameter, effect_class
from .paper_check import SURFACES, TABLE_II_MM_S, forward_speed

ROBOT = 'mmir_v2'
CRANK_HZ = 6.0
DURATION_S = 4.0            # checked against CHECK_DURATION_S in the page
CHECK_DURATION_S = 10.0
SIM_V1, SIM_V2, EXP_V1, EXP_V2 = range(4)   # Table II columns
GRID_POINTS_1D = 13         # grid per parameter for one-parameter candidates
GRID_POINTS_2D = 7          # per parameter for two-parameter candidates
GRID_POINTS_PAIR = 5        # per parameter for pairs of effects (at most 3 for 3+ parameters)
REFINE_EVALUATIONS = 40     # least-squares function evaluations after the grid
PAIR_COUNT = 3              # pairs are formed among this many best single effects
SNAP = 1e-4                 # coordinates this close to a bound are tried on the bound
LOG_SCALE_RATIO = 100.0     # parameters with upper/lower above this are fitted in log space
MASS_SPLIT_PAPER = 0.45     # Section 7.2.1.1: 45 % of the mass on the front module
TRACKING_WINDOW_S = 2.0     # Figs. 7-8 span about two seconds
SLIP_FLOOR_PERCENT = 0.01   # slip peaks below this count as no slip

# Section 7.2.1.1, V2 on carpet: (mean, std) of the tracking errors, mm and mm/s.
PAPER_TRACKING = {2.0: {'position_mm': (13.2, 4.4), 'velocity_mm_s': (-2.6, 28.0)},
                  6.0: {'position_mm': (3.8, 19.8), 'velocity_mm_s': (-42.2, 73.1)}}
PAPER_SLIP_PERCENT = {2.0: (7.77, 0.04), 6.0: (9.4, 5.0)}   # electronics, motor
PAPER_PEAK_SPEED_MM_S = {2.0: 210.0, 6.0: 470.0}


# --------------------------------------------------------------------------- accuracy


def experimental_mm_s(surfaces=SURFACES) -> np.ndarray:
    """Table II's experimental V2 speeds (mm/s)."""
    return np.array([TABLE_II_MM_S[s][EXP_V2] for s in surfaces])


def zero_speed_scale_mm_s() -> float:
    """The speed (mm/s) an error is measured against where the paper measured 0.

    The slowest speed measured on a surface where the robot moved: a model
    speed on aluminium counts like the same error relative to that surface.
    """
    return min(v for v in experimental_mm_s() if v > 0.0)


def relative_errors(model_mm_s, surfaces=SURFACES) -> np.ndarray:
    """(model - experiment) / scale per surface; scale is the experiment or, at 0, the floor."""
    exp = experimental_mm_s(surfaces)
    scale = np.where(exp > 0.0, exp, zero_speed_scale_mm_s())
    return (np.asarray(model_mm_s, float) - exp) / scale


def accuracy_percent(model_mm_s: float, measured_mm_s: float) -> float:
    """100 - |error| % as the paper scores its model; NaN where the measurement is 0."""
    if measured_mm_s == 0.0:
        return math.nan
    return 100.0 - 100.0 * abs(model_mm_s - measured_mm_s) / measured_mm_s


def paper_accuracy(column_sim: int, column_exp: int) -> dict[str, float]:
    """The paper's model against its experiment, per moving surface (%)."""
    return {s: accuracy_percent(TABLE_II_MM_S[s][column_sim], TABLE_II_MM_S[s][column_exp])
            for s in SURFACES if TABLE_II_MM_S[s][column_exp] > 0.0}


# --------------------------------------------------------------------------- candidates


@dataclass(frozen=True)
class Candidate:
    """One effect or a combination, with its free parameters in order."""

    effects: tuple[str, ...]

    @property
    def label(self) -> str:
        """The effect names joined by ' + '."""
        return ' + '.join(self.effects)

    @property
    def parameters(self) -> list[tuple[str, EffectParameter]]:
        """(effect, parameter) for every free parameter."""
        return [(name, p) for name in self.effects for p in effect_class(name).parameters]

    def values(self, unit_x) -> dict[str, dict[str, float]]:
        """Physical parameter values per effect from coordinates in [0, 1]."""
        out: dict[str, dict[str, float]] = {name: {} for name in self.effects}
        for (name, p), u in zip(self.parameters, unit_x, strict=True):
            out[name][p.name] = to_physical(p, float(u))
        return out

    def build(self, unit_x) -> list:
        """The effect objects for coordinates in [0, 1]."""
        return [create_effect(name, **kw) for name, kw in self.values(unit_x).items()]

    def neutral_unit(self) -> np.ndarray:
        """Coordinates of every parameter's neutral value."""
        return np.array([to_unit(p, p.neutral) for _, p in self.parameters])


def _log_scaled(p: EffectParameter) -> bool:
    return p.lower > 0.0 and p.upper / p.lower >= LOG_SCALE_RATIO


def to_physical(p: EffectParameter, u: float) -> float:
    """Parameter value at coordinate u in [0, 1] (log-spaced for wide positive ranges)."""
    u = min(max(u, 0.0), 1.0)
    if _log_scaled(p):
        value = math.exp(math.log(p.lower) + u * (math.log(p.upper) - math.log(p.lower)))
        return float(min(max(value, p.lower), p.upper))     # exp(log(x)) may round past x
    return float(p.lower + u * (p.upper - p.lower))


def to_unit(p: EffectParameter, value: float) -> float:
    """Inverse of to_physical."""
    if _log_scaled(p):
        return (math.log(value) - math.log(p.lower)) / (math.log(p.upper) - math.log(p.lower))
    return (value - p.lower) / (p.upper - p.lower)


class SpeedModel:
    """The model's V2 6 Hz average forward velocity (mm/s), cached per parameter point."""

    def __init__(self, duration_s: float = DURATION_S):
        self.duration_s = duration_s
        self.params = {s: ModelParameters.load(ROBOT, s) for s in SURFACES}
        self.cache: dict[tuple, float] = {}
        self.runs = 0

    def speed(self, candidate: Candidate, unit_x, surface: str) -> float:
        """Speed on one surface at coordinates unit_x."""
        key = (candidate.effects, tuple(round(float(u), 12) for u in unit_x), surface)
        if key not in self.cache:
            self.runs += 1
            self.cache[key] = 1000.0 * self.run_speed(surface, candidate.build(unit_x))
        return self.cache[key]

    def run_speed(self, surface: str, effects) -> float:
        """Path speed (m/s) of one run with these effect objects."""
        run = simulate(self.params[surface], CommandSchedule.constant(CRANK_HZ),
                       self.duration_s, effects=effects)
        return path_speed(run)

    def speeds(self, candidate: Candidate, unit_x, surfaces=SURFACES) -> np.ndarray:
        """Speeds on several surfaces."""
        return np.array([self.speed(candidate, unit_x, s) for s in surfaces])

    def base(self) -> np.ndarray:
        """The base model's speeds on all surfaces (no effect)."""
        return np.array([1000.0 * self.run_speed(s, []) for s in SURFACES])


def path_speed(run, skip_s: float = 1.0) -> float:
    """Average speed (m/s) along the path of the modules' midpoint, over whole crank turns.

    The midpoint is sampled at every completed crank turn after skip_s, so the
    stroke's back and forth inside a turn does not count; for a straight run
    this is the paper's average forward velocity. Unlike the distance along
    the initial forward axis, it does not fall when an effect only makes the
    robot curve, and it follows the crank's own turns when the crank slows.
    """
    centre = 0.5 * (run.poses[:, [0, 1]] + run.poses[:, [3, 4]])
    turns = np.maximum.accumulate(run.crank_angle / (2.0 * math.pi))
    first = math.ceil(float(np.interp(min(skip_s, 0.5 * run.t[-1]), run.t, turns)))
    last = math.floor(float(turns[-1]))
    if last <= first:
        return 0.0
    times = np.interp(np.arange(first, last + 1), turns, run.t)
    points = np.column_stack([np.interp(times, run.t, centre[:, i]) for i in (0, 1)])
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)) / (times[-1] - times[0]))


def grid(candidate: Candidate) -> np.ndarray:
    """Grid of coordinates over the parameter bounds (rows are points)."""
    n = len(candidate.parameters)
    if len(candidate.effects) > 1:
        points = GRID_POINTS_PAIR if n <= 2 else 3
    else:
        points = GRID_POINTS_1D if n == 1 else GRID_POINTS_2D
    axis = np.linspace(0.0, 1.0, points)
    return np.array(list(itertools.product(axis, repeat=n)))


@dataclass
class Fit:
    """A fitted parameter set on some surfaces."""

    candidate: Candidate
    fitted_on: tuple[str, ...]
    unit_x: np.ndarray
    cost: float                     # 0.5 * sum of squared relative errors on fitted_on
    values: dict[str, dict[str, float]] = field(init=False)

    def __post_init__(self):
        self.values = self.candidate.values(self.unit_x)


def fit(model: SpeedModel, candidate: Candidate, surfaces=SURFACES, starts=()) -> Fit:
    """Best grid point (or given start) on these surfaces, refined by bounded least squares."""
    surfaces = tuple(surfaces)

    def residuals(u):
        return relative_errors(model.speeds(candidate, u, surfaces), surfaces)

    points = np.vstack([grid(candidate), *[np.atleast_2d(u) for u in starts]])
    costs = [0.5 * float(np.sum(residuals(u) ** 2)) for u in points]
    start = points[int(np.argmin(costs))]
    best = Fit(candidate, surfaces, start, min(costs))
    # Finite differences over 2 % of each range: the speed is not smooth at stick-slip changes.
    result = least_squares(residuals, start, bounds=(0.0, 1.0), diff_step=0.02,
                           max_nfev=REFINE_EVALUATIONS, method='trf')
    if result.cost < best.cost:
        best = Fit(candidate, surfaces, result.x, float(result.cost))
    # A parameter left a hair inside its bound is set on it, unless that costs more
    # than a millionth.
    snapped = np.where(best.unit_x < SNAP, 0.0, np.where(best.unit_x > 1.0 - SNAP, 1.0,
                                                            best.unit_x))
    snapped_cost = 0.5 * float(np.sum(residuals(snapped) ** 2))
    if snapped_cost <= best.cost * (1.0 + 1e-6) + 1e-12:
        best = Fit(candidate, surfaces, snapped, snapped_cost)
    return best


@dataclass
class CandidateReport:
    """In-sample fit on all surfaces and the six leave-one-surface-out fits."""

    candidate: Candidate
    full: Fit
    model_mm_s: np.ndarray                  # at the full fit, every surface
    loso: dict[str, Fit]                    # held-out surface -> fit without it
    loso_mm_s: dict[str, float]             # held-out surface -> predicted speed

    def in_sample_accuracy(self) -> dict[str, float]:
        """Accuracy per moving surface at the full fit (%)."""
        return _accuracies(dict(zip(SURFACES, self.model_mm_s, strict=True)))

    def loso_accuracy(self) -> dict[str, float]:
        """Accuracy per moving surface predicted by the fit that did not see it (%)."""
        return _accuracies(self.loso_mm_s)


def _accuracies(speeds: dict[str, float]) -> dict[str, float]:
    return {s: accuracy_percent(v, TABLE_II_MM_S[s][EXP_V2]) for s, v in speeds.items()
            if TABLE_II_MM_S[s][EXP_V2] > 0.0}


def evaluate(model: SpeedModel, candidate: Candidate, members=()) -> CandidateReport:
    """Fit on all six surfaces, then once per surface left out.

    members: reports of the candidate's single effects, in order; their fits
    on the same surfaces, joined, are extra starting points (so a pair does
    no worse than either of its effects alone).
    """
    def joined(pick):
        """All members at their own fits, and each alone with the others neutral."""
        if not members:
            return []
        fitted = [pick(m) for m in members]
        neutral = [m.candidate.neutral_unit() for m in members]
        alone = [np.concatenate([fitted[j] if j == i else neutral[j]
                                 for j in range(len(members))]) for i in range(len(members))]
        return [np.concatenate(fitted), *alone]

    full = fit(model, candidate, starts=joined(lambda m: m.full.unit_x))
    loso, predicted = {}, {}
    for held_out in SURFACES:
        others = tuple(s for s in SURFACES if s != held_out)
        loso[held_out] = fit(model, candidate, others,
                             starts=joined(lambda m, h=held_out: m.loso[h].unit_x))
        predicted[held_out] = model.speed(candidate, loso[held_out].unit_x, held_out)
    return CandidateReport(candidate, full, model.speeds(candidate, full.unit_x), loso,
                           predicted)


def worst(accuracies: dict[str, float]) -> float:
    """The lowest accuracy (%)."""
    return min(accuracies.values())


def evaluate_catalogue(model: SpeedModel, progress=None) -> tuple[list, list]:
    """Every catalogue effect, then pairs of the best few; each list best first.

    Ranked by the worst leave-one-surface-out accuracy over the moving
    surfaces; pairs are formed among the PAIR_COUNT single effects with the
    lowest in-sample cost, started from their single fits.
    """
    def rank(reports):
        return sorted(reports, key=lambda r: -worst(r.loso_accuracy()))

    singles = []
    for name in effect_names():
        if progress:
            progress(name)
        singles.append(evaluate(model, Candidate((name,))))
    singles = rank(singles)
    # Pairs among the effects that lower the in-sample cost most.
    leaders = sorted(singles, key=lambda r: r.full.cost)[:PAIR_COUNT]
    pairs = []
    for first, second in itertools.combinations(leaders, 2):
        candidate = Candidate(first.candidate.effects + second.candidate.effects)
        if progress:
            progress(candidate.label)
        pairs.append(evaluate(model, candidate, (first, second)))
    return singles, rank(pairs)


# --------------------------------------------------------------------------- tracking


def _run(crank_hz: float, effects, duration_s: float):
    return simulate(ModelParameters.load(ROBOT, 'carpet'), CommandSchedule.constant(crank_hz),
                    duration_s, effects=effects)


def _average_speed_mm_s(run, crank_hz: float) -> float:
    return 1000.0 * average_forward_velocity(run.t, run.poses[:, 0], run.poses[:, 3],
                                             np.full(run.t.size, crank_hz))


def slip_percent(run, skip_s: float = 1.0) -> tuple[float, float]:
    """Each module's backward slip peak as % of its forward peak (electronics, motor)."""
    keep = run.t >= skip_s
    out = []
    for column in (0, 3):
        v = run.velocities[keep, column]
        out.append(float(100.0 * max(-v.min(), 0.0) / v.max()))
    return out[0], out[1]


def tracking_error(sim, reference, window_s: float = TRACKING_WINDOW_S
                   ) -> tuple[tuple[float, float], tuple[float, float]]:
    """(mean, std) of sim minus reference over both modules: position (mm), velocity (mm/s).

    Forward (x) positions and velocities, samples in [0, window_s].
    """
    keep = sim.t <= window_s + 1e-9
    dx = np.concatenate([sim.poses[keep, c] - reference.poses[keep, c] for c in (0, 3)])
    dv = np.concatenate([sim.velocities[keep, c] - reference.velocities[keep, c]
                         for c in (0, 3)])
    return ((1000.0 * dx.mean(), 1000.0 * dx.std()), (1000.0 * dv.mean(), 1000.0 * dv.std()))


def shift_spread(run, shift_s: float, window_s: float = TRACKING_WINDOW_S,
                 skip_s: float = 1.0) -> tuple[float, float]:
    """Std of position (mm) and velocity (mm/s) differences between a run and itself shifted.

    Over both modules and a window of window_s after skip_s: the spread a pure
    timing mismatch of shift_s between a model and a measurement would give.
    """
    t = run.t[(run.t >= skip_s) & (run.t <= skip_s + window_s)]
    dx, dv = [], []
    for c in (0, 3):
        dx.append(np.interp(t + shift_s, run.t, run.poses[:, c]) - np.interp(t, run.t,
                                                                             run.poses[:, c]))
        dv.append(np.interp(t + shift_s, run.t, run.velocities[:, c])
                  - np.interp(t, run.t, run.velocities[:, c]))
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


def slip_matching_split(crank_hz: float = CRANK_HZ) -> tuple[float, tuple[float, float]]:
    """The front mass fraction whose slip peaks best match the paper's, and those peaks (%).

    Least squares on the two modules' slip peaks (% of forward peak) on
    carpet, over mass_split's bounds: a grid, then a bounded scalar search.
    """
    target = np.array(PAPER_SLIP_PERCENT[crank_hz])
    bounds = next(p for p in effect_class('mass_split').parameters)

    def slips(fraction):
        effect = create_effect('mass_split', front_fraction=fraction)
        return np.array(slip_percent(_run(crank_hz, [effect], TRACKING_WINDOW_S + 2.0)))

    def cost(fraction):
        return float(np.sum((slips(fraction) - target) ** 2))

    fractions = np.linspace(bounds.lower, bounds.upper, 41)
    best = int(np.argmin([cost(f) for f in fractions]))
    low, high = fractions[max(best - 1, 0)], fractions[min(best + 1, fractions.size - 1)]
    found = minimize_scalar(cost, bounds=(low, high), method='bounded',
                            options={'xatol': 1e-4})
    fraction = float(found.x) if found.fun <= cost(fractions[best]) else float(fractions[best])
    peaks = slips(fraction)
    return fraction, (float(peaks[0]), float(peaks[1]))


def tracking_comparison(crank_hz: float) -> dict:
    """What the model says about Section 7.2's tracking figures at one crank frequency."""
    duration = TRACKING_WINDOW_S + 2.0
    even = _run(crank_hz, [], duration)
    split = _run(crank_hz, [create_effect('mass_split', front_fraction=MASS_SPLIT_PAPER)],
                 duration)
    paper = PAPER_TRACKING[crank_hz]
    shift = shift_for_velocity_spread(split, paper['velocity_mm_s'][1], crank_hz)
    shifted = shift_spread(split, shift) if math.isfinite(shift) else (math.nan, math.nan)
    return {
        'crank_hz': crank_hz,
        'speed_even_mm_s': _average_speed_mm_s(even, crank_hz),
        'speed_split_mm_s': _average_speed_mm_s(split, crank_hz),
        'peak_even_mm_s': 1000.0 * float(np.max(even.velocities[even.t >= 1.0][:, [0, 3]])),
        'peak_split_mm_s': 1000.0 * float(np.max(split.velocities[split.t >= 1.0][:, [0, 3]])),
        'slip_even': slip_percent(even),
        'slip_split': slip_percent(split),
        'split_vs_even': tracking_error(split, even),
        'shift_s': shift,
        'shift_position_spread_mm': shifted[0],
        'paper': paper,
    }


# --------------------------------------------------------------------------- report


def _f(value: float, digits: int = 1, sign: bool = False) -> str:
    if value is None or not math.isfinite(value):
        return '-'
    return f'{value:+.{digits}f}' if sign else f'{value:.{digits}f}'


def _values_text(values: dict[str, dict[str, float]]) -> str:
    units = {(name, p.name): p.unit for name in values for p in effect_class(name).parameters}
    parts = []
    for name, kw in values.items():
        for key, v in kw.items():
            unit = units[(name, key)]
            parts.append(f'{name}.{key} = {v:.4g}' + ('' if unit == '1' else f' {unit}'))
    return ', '.join(parts)


def _range(acc: dict[str, float]) -> str:
    values = list(acc.values())
    return f'{min(values):.1f}-{max(values):.1f} (mean {np.mean(values):.1f})'


def _summary_table(reports: list[CandidateReport]) -> list[str]:
    lines = ['| candidate | fitted on all six surfaces | in-sample accuracy (%) '
             '| leave-one-out accuracy (%) | aluminium, in / out (mm/s) |',
             '|---|---|---|---|---|']
    for r in reports:
        alu = SURFACES.index('anodized_aluminum')
        lines.append(f'| {r.candidate.label} | {_values_text(r.full.values)} | '
                     f'{_range(r.in_sample_accuracy())} | {_range(r.loso_accuracy())} | '
                     f'{r.model_mm_s[alu]:.1f} / {r.loso_mm_s["anodized_aluminum"]:.1f} |')
    return lines


def _detail(r: CandidateReport) -> list[str]:
    in_acc, out_acc = r.in_sample_accuracy(), r.loso_accuracy()
    lines = [f'### {r.candidate.label}', '',
             f'Fitted on all six surfaces: {_values_text(r.full.values)} '
             f'(cost {r.full.cost:.4f}).', '',
             '| surface | experiment (mm/s) | model, fitted (mm/s) | accuracy (%) '
             '| left out: predicted (mm/s) | accuracy (%) | parameters fitted without it |',
             '|---|---|---|---|---|---|---|']
    for s, v in zip(SURFACES, r.model_mm_s, strict=True):
        lines.append(f'| {s} | {TABLE_II_MM_S[s][EXP_V2]:.1f} | {v:.1f} | '
                     f'{_f(in_acc.get(s, math.nan))} | {r.loso_mm_s[s]:.1f} | '
                     f'{_f(out_acc.get(s, math.nan))} | {_values_text(r.loso[s].values)} |')
    return [*lines, '']


def _speed_rows(title: str, speeds, scored: bool = True) -> list[str]:
    acc = _accuracies(dict(zip(SURFACES, speeds, strict=True))) if scored else {}
    return [f'| {title} | ' + ' | '.join(
        f'{v:.1f}' + (f' ({acc[s]:.1f} %)' if s in acc else '')
        for s, v in zip(SURFACES, speeds, strict=True)) + f' | {_range(acc) if acc else "-"} |']


def _duration_check(reports: list[CandidateReport]) -> list[str]:
    longer = SpeedModel(CHECK_DURATION_S)
    lines = [f'| candidate | largest change of a fitted speed, {DURATION_S:g} s -> '
             f'{CHECK_DURATION_S:g} s (mm/s) | surface | largest difference, speed along the '
             f'initial x axis minus path speed, {DURATION_S:g} s (mm/s) | surface |',
             '|---|---|---|---|---|']
    for r in reports:
        change = longer.speeds(r.candidate, r.full.unit_x) - r.model_mm_s
        along_x = np.array([1000.0 * forward_speed(ModelParameters.load(ROBOT, s), CRANK_HZ,
                                                   DURATION_S, r.candidate.build(r.full.unit_x))
                            for s in SURFACES]) - r.model_mm_s
        i, j = int(np.argmax(np.abs(change))), int(np.argmax(np.abs(along_x)))
        lines.append(f'| {r.candidate.label} | {change[i]:+.2f} | {SURFACES[i]} | '
                     f'{along_x[j]:+.2f} | {SURFACES[j]} |')
    return lines


def _tracking_section() -> list[str]:
    out = ['## Section 7.2 tracking errors beside the model with a 45/55 mass split', '',
           'The paper gives, for V2 on carpet, the mean and standard deviation of the '
           'position and velocity tracking errors between its simulation and its optical '
           'tracker (Figs. 7, 8), the slip peaks and the peak module speeds, and says the '
           'measured difference between the modules\' slip was reproduced with 45 % of the '
           'mass on the front (electronics) module. We do not have its measured '
           'trajectories, so the tracking errors themselves cannot be recomputed: a '
           'tracking error needs the measured curve sample by sample, and the paper does not '
           'say over which window, over which module(s), or in which sign (simulation minus '
           'experiment is assumed here). What can be compared is below.', '']
    rows = [tracking_comparison(hz) for hz in sorted(PAPER_TRACKING)]
    out += ['| quantity | 2 Hz: model, equal masses | 2 Hz: model, 45/55 | 2 Hz: paper '
            '| 6 Hz: model, equal masses | 6 Hz: model, 45/55 | 6 Hz: paper |',
            '|---|---|---|---|---|---|---|']

    def line(name, even, split, paper):
        cells = []
        for r in rows:
            cells += [even(r), split(r), paper(r)]
        out.append(f'| {name} | ' + ' | '.join(cells) + ' |')

    line('average forward velocity (mm/s)', lambda r: _f(r['speed_even_mm_s']),
         lambda r: _f(r['speed_split_mm_s']),
         lambda r: f'{TABLE_II_MM_S["carpet"][EXP_V2]:.1f} (Table II exp.)'
         if r['crank_hz'] == CRANK_HZ else 'not given')
    line('peak module speed (mm/s)', lambda r: _f(r['peak_even_mm_s'], 0),
         lambda r: _f(r['peak_split_mm_s'], 0),
         lambda r: f'{PAPER_PEAK_SPEED_MM_S[r["crank_hz"]]:.0f}')
    line('electronics slip peak (% of forward peak)', lambda r: _f(r['slip_even'][0], 2),
         lambda r: _f(r['slip_split'][0], 2),
         lambda r: f'{PAPER_SLIP_PERCENT[r["crank_hz"]][0]:g}')
    line('motor slip peak (% of forward peak)', lambda r: _f(r['slip_even'][1], 2),
         lambda r: _f(r['slip_split'][1], 2),
         lambda r: f'{PAPER_SLIP_PERCENT[r["crank_hz"]][1]:g}')
    out += ['', f'How far the mass split alone moves the model (45/55 minus equal masses, '
            f'both modules, first {TRACKING_WINDOW_S:g} s from rest), beside the paper\'s '
            'tracking errors (its simulation minus its measurement):', '',
            '| crank (Hz) | position, 45/55 minus equal (mm) | paper position error (mm) '
            '| velocity, 45/55 minus equal (mm/s) | paper velocity error (mm/s) |',
            '|---|---|---|---|---|']
    for r in rows:
        (pm, ps), (vm, vs) = r['split_vs_even']
        paper = r['paper']
        out.append(f'| {r["crank_hz"]:g} | {pm:+.1f} +/- {ps:.1f} | '
                   f'{paper["position_mm"][0]:+.1f} +/- {paper["position_mm"][1]:.1f} | '
                   f'{vm:+.1f} +/- {vs:.1f} | {paper["velocity_mm_s"][0]:+.1f} +/- '
                   f'{paper["velocity_mm_s"][1]:.1f} |')
    out += ['', 'Readings of the paper\'s figures that the model supports or rules out:', '']
    for r in rows:
        hz, paper = r['crank_hz'], r['paper']
        v_mean, v_std = paper['velocity_mm_s']
        p_mean, p_std = paper['position_mm']
        period_ms = 1000.0 / hz
        split_change = r['speed_split_mm_s'] - r['speed_even_mm_s']
        # A straight-ramp position error e(t) = e0 + v_mean t has std |v_mean| T / sqrt(12).
        window = p_std * math.sqrt(12.0) / abs(v_mean)
        start = p_mean - v_mean * window / 2.0
        out.append(
            f'- {hz:g} Hz: if the position error were a straight drift at the mean velocity '
            f'error {v_mean:+.1f} mm/s, its spread {p_std:.1f} mm would need a window of '
            f'{window:.1f} s and its mean {p_mean:+.1f} mm a starting offset of {start:+.1f} mm '
            f'(over {TRACKING_WINDOW_S:g} s it would spread '
            f'{abs(v_mean) * TRACKING_WINDOW_S / math.sqrt(12.0):.1f} mm). '
            + ('That is about the length of the figure, so the three numbers are consistent '
               'with a run that started offset from the simulation and then drifted; '
               if window <= 1.5 * TRACKING_WINDOW_S else
               'That is longer than the figure, so the error is mostly a constant offset, not '
               'a drift; ')
            + (f'the mean velocity error is {abs(v_mean) / abs(split_change):.0f} times the '
               f'{split_change:+.1f} mm/s by which the 45/55 split changes the model\'s '
               'speed, so the split does not account for it.'
               if abs(split_change) >= 0.05 else
               'the 45/55 split does not change the model\'s speed here, so it cannot '
               'account for it.'))
        if math.isfinite(r['shift_s']):
            out.append(
                f'- {hz:g} Hz: a pure timing mismatch of {1000 * r["shift_s"]:.1f} ms '
                f'({100 * r["shift_s"] * hz:.0f} % of the {period_ms:.0f} ms cycle) between '
                f'two copies of the 45/55 model gives the paper\'s velocity spread '
                f'{v_std:.1f} mm/s; the same mismatch gives a position spread of only '
                f'{r["shift_position_spread_mm"]:.1f} mm (paper: {p_std:.1f} mm). The '
                'velocity spread is what a small phase error produces; the position spread '
                'needs a drift, not a phase error. Neither is evidence about friction.')
        else:
            out.append(f'- {hz:g} Hz: no timing mismatch up to half a cycle reaches the '
                       f'paper\'s velocity spread of {v_std:.1f} mm/s in the 45/55 model.')
        (e_split, m_split), (e_even, m_even) = r['slip_split'], r['slip_even']
        paper_e, paper_m = PAPER_SLIP_PERCENT[hz]
        if max(e_split, m_split, e_even, m_even) < SLIP_FLOOR_PERCENT:
            out.append(f'- {hz:g} Hz: neither module slips back in the model, with either '
                       f'mass split (paper: electronics {paper_e:g} %, motor {paper_m:g} %); '
                       f'the model\'s peak module speed is {r["peak_split_mm_s"]:.0f} mm/s '
                       f'against the paper\'s {PAPER_PEAK_SPEED_MM_S[hz]:.0f} mm/s, so at '
                       'this frequency the model\'s stroke is gentler than the prototype\'s.')
        else:
            more = 'more' if e_split > m_split else 'less'
            out.append(f'- {hz:g} Hz: with 45/55 the model\'s electronics module slips {more} '
                       f'than the motor module ({e_split:.2f} % vs {m_split:.2f} %; paper '
                       f'{paper_e:g} % vs {paper_m:g} %; equal masses {e_even:.2f} % vs '
                       f'{m_even:.2f} %).')
    fraction, (e_fit, m_fit) = slip_matching_split(CRANK_HZ)
    e_paper, m_paper = PAPER_SLIP_PERCENT[CRANK_HZ]
    six = next(r for r in rows if r['crank_hz'] == CRANK_HZ)
    out.append(f'- {CRANK_HZ:g} Hz: the front mass fraction whose slip peaks best match the '
               f'paper\'s ({e_paper:g} %, {m_paper:g} %) in this model is {fraction:.3f}, '
               f'giving {e_fit:.2f} % and {m_fit:.2f} %; with {MASS_SPLIT_PAPER:.2f} the motor '
               f'module\'s slip goes from {six["slip_even"][1]:.2f} % to '
               f'{six["slip_split"][1]:.2f} % and the electronics module\'s from '
               f'{six["slip_even"][0]:.2f} % to {six["slip_split"][0]:.2f} %.')
    out += ['', 'Cannot be compared without the measured trajectories: the tracking errors '
            'themselves, the phase of the slips within each stroke, and whether the 45/55 '
            'split (found on the paper\'s model, with its friction reading) is the one this '
            'model needs; the slip peaks above are the only measured quantities that bear on '
            'the mass split, and they are single figures without a spread.']
    return out


def build_report(progress=None) -> str:
    """The markdown page: fits of every effect against Table II's experimental V2 column."""
    model = SpeedModel()
    base = model.base()
    base_along_x = np.array([1000.0 * forward_speed(model.params[s], CRANK_HZ, DURATION_S)
                             for s in SURFACES])
    singles, pairs = evaluate_catalogue(model, progress)
    paper_v2, paper_v1 = paper_accuracy(SIM_V2, EXP_V2), paper_accuracy(SIM_V1, EXP_V1)
    both = list(paper_v2.values()) + list(paper_v1.values())
    floor = zero_speed_scale_mm_s()
    out = ['# Catalogue effects against the paper\'s measured speeds', '',
           'Generated by `ros2 run mmir_sim paper_effects --out docs/effects_vs_paper.md` '
           'from the model and the paper\'s Table II; do not edit by hand.', '',
           f'Target: Table II\'s experimental V2 column (6 Hz). Model: MMIR V2 at '
           f'{CRANK_HZ:g} Hz, average speed along the path of the modules\' midpoint over '
           f'whole crank turns after 1 s of a {DURATION_S:g} s run from rest (for a straight '
           'run the paper\'s average forward velocity: on the base model it differs from '
           'paper_check\'s speed along the forward axis by at most '
           f'{np.max(np.abs(base - base_along_x)):.2f} mm/s). The base model is the reading '
           'of the friction law that best matches the paper\'s simulated column '
           '(docs/model_vs_paper.md). '
           'Each candidate has one parameter set for all six surfaces, fitted by bounded '
           'least squares on relative errors (model - experiment) / experiment, started from '
           'the best point of a grid over the parameter bounds; on aluminium, where the '
           f'robot did not move, the error is measured against {floor:.1f} mm/s, the slowest '
           'speed of a surface where it did. Accuracy is 100 - |error| % as the paper '
           'scores its model (undefined on aluminium, whose speed is listed in mm/s). '
           'Leave-one-surface-out (LOSO): fit on five surfaces, predict the sixth; the '
           'paper\'s model was not fitted to these measurements, so LOSO is the fair '
           'comparison with its accuracy.', '',
           '## The paper\'s own accuracy (Table II, simulated vs experimental)', '',
           '| surface | V2 sim | V2 exp | V2 accuracy (%) | V1 sim | V1 exp '
           '| V1 accuracy (%) |', '|---|---|---|---|---|---|---|']
    for s in SURFACES:
        sim1, sim2, exp1, exp2 = TABLE_II_MM_S[s]
        out.append(f'| {s} | {sim2:.1f} | {exp2:.1f} | {_f(paper_v2.get(s, math.nan))} | '
                   f'{sim1:.1f} | {exp1:.1f} | {_f(paper_v1.get(s, math.nan))} |')
    out += ['', f'V2: {_range(paper_v2)} %; V1: {_range(paper_v1)} %; both robots '
            f'{min(both):.1f}-{max(both):.1f} %, the paper\'s "73-98.5 %" (its lower bound is '
            'V1 on floor tiles; V2 alone does no worse than '
            f'{worst(paper_v2):.1f} %).', '',
            '## Base model and the fitted candidates (V2, 6 Hz, mm/s, accuracy in brackets)',
            '', '| model | ' + ' | '.join(SURFACES) + ' | accuracy (%) |',
            '|---|' + '---|' * (len(SURFACES) + 1)]
    out += _speed_rows('experiment (Table II)', experimental_mm_s(), scored=False)
    out += _speed_rows('paper\'s simulation', [TABLE_II_MM_S[s][SIM_V2] for s in SURFACES])
    out += _speed_rows('base model', base)
    for r in singles + pairs:
        out += _speed_rows(f'{r.candidate.label}, fitted', r.model_mm_s)
    out += ['', '## Ranking (best worst-case leave-one-out accuracy first)', '',
            '### Single effects', '', *_summary_table(singles), '',
            f'### Pairs of the {PAIR_COUNT} single effects with the lowest in-sample cost', '',
            *_summary_table(pairs), '']
    out += _verdict(base, singles, pairs, paper_v2)
    out += ['', '## Per candidate: fitted speeds and leave-one-surface-out predictions', '']
    for r in singles + pairs:
        out += _detail(r)
    out += ['## Run length check', '',
            f'Fits use {DURATION_S:g} s runs; the fitted parameter sets rerun for '
            f'{CHECK_DURATION_S:g} s (friction_drift depends on the run length by nature: the '
            'coefficients keep changing). The last columns show why the fits use the path '
            'speed rather than the distance along the initial forward axis: an effect that '
            'makes the robot curve (servo_misalignment) lowers the latter more the longer the '
            'run, which a fit would otherwise exploit.', '', *_duration_check(singles + pairs),
            '']
    out += _tracking_section()
    out += ['', f'Model runs for the fits: {model.runs}.']
    return '\n'.join(out) + '\n'


def _verdict(base, singles, pairs, paper_v2) -> list[str]:
    base_acc = _accuracies(dict(zip(SURFACES, base, strict=True)))
    everything = singles + pairs
    best_in = min(everything, key=lambda r: r.full.cost)
    best_out = max(everything, key=lambda r: worst(r.loso_accuracy()))
    base_cost = 0.5 * float(np.sum(relative_errors(base) ** 2))
    helpful = [r for r in singles if r.full.cost < 0.9 * base_cost]
    beats = [r for r in everything if worst(r.loso_accuracy()) > worst(paper_v2)]
    base_mean = float(np.mean(list(base_acc.values())))
    above_base = [r for r in everything
                  if np.mean(list(r.loso_accuracy().values())) > base_mean]
    mean_beats = [r for r in everything
                  if np.mean(list(r.loso_accuracy().values())) > np.mean(list(paper_v2.values()))]
    lines = ['## Verdict', '',
             f'- Base model against the experiment: {_range(base_acc)} % (cost '
             f'{base_cost:.4f}); the paper\'s own V2 simulation: {_range(paper_v2)} %.',
             f'- Best in-sample fit: {best_in.candidate.label} '
             f'({_values_text(best_in.full.values)}), '
             f'{_range(best_in.in_sample_accuracy())} %, cost {best_in.full.cost:.4f}.',
             f'- Best out of sample (worst LOSO accuracy): {best_out.candidate.label}, LOSO '
             f'{_range(best_out.loso_accuracy())} %.',
             '- Single effects that lower the in-sample cost by more than 10 % from the base '
             'model: ' + (', '.join(f'{r.candidate.label} ({r.full.cost:.4f})' for r in helpful)
                          or 'none') + '.',
             '- Candidates whose worst LOSO accuracy beats the paper\'s worst V2 accuracy '
             f'({worst(paper_v2):.1f} %): ' + (', '.join(
                 f'{r.candidate.label} ({worst(r.loso_accuracy()):.1f} %)' for r in beats)
                 or 'none') + '.',
             '- Candidates whose mean LOSO accuracy beats the paper\'s mean V2 accuracy '
             f'({np.mean(list(paper_v2.values())):.1f} %): ' + (', '.join(
                 f'{r.candidate.label} ({np.mean(list(r.loso_accuracy().values())):.1f} %)'
                 for r in mean_beats) or 'none') + '.',
             '- Candidates whose mean LOSO accuracy beats the base model with no effect '
             f'({base_mean:.1f} %, nothing fitted): ' + (', '.join(
                 f'{r.candidate.label} ({np.mean(list(r.loso_accuracy().values())):.1f} %)'
                 for r in above_base) or 'none') + '.',
             '- Caveats: six numbers, each the mean of 10 trials whose spread the paper does '
             'not give, with friction coefficients whose own standard deviations (Table I) '
             'move the model by more than some of these gaps; a one-parameter effect fitted '
             'to five numbers can still be a proxy for per-surface friction error rather '
             'than the physics its name says. Parameters that swing between LOSO folds '
             '(per-candidate tables) are not identified by these data.']
    return lines


def main(argv: list[str] | None = None) -> int:
    """Write the page (or print it); progress on stderr."""
    parser = argparse.ArgumentParser(prog='paper_effects', description=__doc__.split('\n')[0])
    parser.add_argument('--out', help='markdown file to write (default: print)')
    args = parser.parse_args(argv)
    report = build_report(progress=lambda name: print(f'fitting {name}', file=sys.stderr,
                                                      flush=True))
    if args.out:
        with open(args.out, 'w', encoding='utf-8') as stream:
            stream.write(report)
        print(f'wrote {args.out}')
    else:
        sys.stdout.write(report)
    return 0


if __name__ == '__main__':
    sys.exit(main())
