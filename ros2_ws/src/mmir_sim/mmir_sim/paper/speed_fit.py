"""Catalogue effects fitted across surfaces to Table II's measured V2 speeds.

For each catalogue effect (and pairs of the best few) one parameter set,
shared by all six surfaces, is fitted so that the model's average forward
velocity at 6 Hz best matches the experimental column; leave-one-surface-out
(LOSO) fits score each candidate on a surface it did not see. Parameters are
fitted in the analysis' own coordinates (analysis.fitting.Coordinates: a
value in [0, 1] per parameter, geometric for ranges spanning decades).
Each candidate's fits (all surfaces, then each left out) are one task of a
batch: the candidates are independent, its fits share its speed cache.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..analysis.fitting import Coordinates
from ..batch import SerialBatch
from ..model import CommandSchedule, ModelParameters, create_effect, effect_names, simulate
from ..model.effects import EffectParameter, effect_class
from .numbers import SURFACES, accuracies, relative_errors

ROBOT = 'mmir_v2'
CRANK_HZ = 6.0
DURATION_S = 4.0  # checked against a longer run in the page
GRID_POINTS_1D = 13  # grid per parameter for one-parameter candidates
GRID_POINTS_2D = 7  # per parameter for two-parameter candidates
GRID_POINTS_PAIR = 5  # per parameter for pairs of effects (at most 3 for 3+ parameters)
REFINE_EVALUATIONS = 40  # least-squares function evaluations after the grid
PAIR_COUNT = 3  # pairs are formed among this many best single effects
SNAP = 1e-4  # coordinates this close to a bound are tried on the bound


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

    @property
    def coordinates(self) -> Coordinates:
        """The fit's coordinates of the parameters, in [0, 1] each."""
        return Coordinates([p for _, p in self.parameters])

    def values(self, unit_x) -> dict[str, dict[str, float]]:
        """Physical parameter values per effect from coordinates in [0, 1]."""
        out: dict[str, dict[str, float]] = {name: {} for name in self.effects}
        values = self.coordinates.to_values(np.asarray(unit_x, dtype=float))
        for (name, p), value in zip(self.parameters, values, strict=True):
            out[name][p.name] = float(value)
        return out

    def build(self, unit_x) -> list:
        """The effect objects for coordinates in [0, 1]."""
        return [create_effect(name, **kw) for name, kw in self.values(unit_x).items()]

    def neutral_unit(self) -> np.ndarray:
        """Coordinates of every parameter's neutral value."""
        return self.coordinates.to_z(np.array([p.neutral for _, p in self.parameters]))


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


class SpeedModel:
    """The model's V2 6 Hz path speed (mm/s), cached per parameter point."""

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
        run = simulate(
            self.params[surface],
            CommandSchedule.constant(CRANK_HZ),
            self.duration_s,
            effects=effects,
        )
        return path_speed(run)

    def speeds(self, candidate: Candidate, unit_x, surfaces=SURFACES) -> np.ndarray:
        """Speeds on several surfaces."""
        return np.array([self.speed(candidate, unit_x, s) for s in surfaces])

    def base(self) -> np.ndarray:
        """The base model's speeds on all surfaces (no effect)."""
        return np.array([1000.0 * self.run_speed(s, []) for s in SURFACES])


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
    cost: float  # 0.5 * sum of squared relative errors on fitted_on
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
    result = least_squares(
        residuals,
        start,
        bounds=(0.0, 1.0),
        diff_step=0.02,
        max_nfev=REFINE_EVALUATIONS,
        method='trf',
    )
    if result.cost < best.cost:
        best = Fit(candidate, surfaces, result.x, float(result.cost))
    # A parameter left a hair inside its bound is set on it, unless that costs more
    # than a millionth.
    snapped = np.where(
        best.unit_x < SNAP, 0.0, np.where(best.unit_x > 1.0 - SNAP, 1.0, best.unit_x)
    )
    snapped_cost = 0.5 * float(np.sum(residuals(snapped) ** 2))
    if snapped_cost <= best.cost * (1.0 + 1e-6) + 1e-12:
        best = Fit(candidate, surfaces, snapped, snapped_cost)
    return best


@dataclass
class CandidateReport:
    """In-sample fit on all surfaces and the six leave-one-surface-out fits.

    runs: the model runs its fits took.
    """

    candidate: Candidate
    full: Fit
    model_mm_s: np.ndarray  # at the full fit, every surface
    loso: dict[str, Fit]  # held-out surface -> fit without it
    loso_mm_s: dict[str, float]  # held-out surface -> predicted speed
    runs: int = 0

    def in_sample_accuracy(self) -> dict[str, float]:
        """Accuracy per moving surface at the full fit (%)."""
        return accuracies(dict(zip(SURFACES, self.model_mm_s, strict=True)))

    def loso_accuracy(self) -> dict[str, float]:
        """Accuracy per moving surface predicted by the fit that did not see it (%)."""
        return accuracies(self.loso_mm_s)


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
        alone = [
            np.concatenate([fitted[j] if j == i else neutral[j] for j in range(len(members))])
            for i in range(len(members))
        ]
        return [np.concatenate(fitted), *alone]

    before = model.runs
    full = fit(model, candidate, starts=joined(lambda m: m.full.unit_x))
    loso, predicted = {}, {}
    for held_out in SURFACES:
        others = tuple(s for s in SURFACES if s != held_out)
        loso[held_out] = fit(
            model, candidate, others, starts=joined(lambda m, h=held_out: m.loso[h].unit_x)
        )
        predicted[held_out] = model.speed(candidate, loso[held_out].unit_x, held_out)
    return CandidateReport(
        candidate, full, model.speeds(candidate, full.unit_x), loso, predicted, model.runs - before
    )


def _evaluate_task(job: tuple, duration_s: float) -> CandidateReport:
    """A task: (candidate, members) evaluated with a speed model of its own."""
    candidate, members = job
    return evaluate(SpeedModel(duration_s), candidate, members)


def worst(accuracy: dict[str, float]) -> float:
    """The lowest accuracy (%)."""
    return min(accuracy.values())


def evaluate_catalogue(
    batch=None, progress=None, duration_s: float = DURATION_S, names=None
) -> tuple[list, list]:
    """Every catalogue effect (or those named), then pairs of the best few; best first each.

    Ranked by the worst leave-one-surface-out accuracy over the moving
    surfaces; pairs are formed among the PAIR_COUNT single effects with the
    lowest in-sample cost, started from their single fits. Each candidate is
    a task of the batch (default: here, one after another);
    progress(message, done, total) reports as they finish.
    """
    batch = batch or SerialBatch()
    names = list(names or effect_names())
    leaders_count = min(PAIR_COUNT, len(names))
    total = len(names) + math.comb(leaders_count, 2)

    def rank(reports):
        return sorted(reports, key=lambda r: -worst(r.loso_accuracy()))

    def report(offset, what):
        return lambda done, n: (
            progress(f'fitted {done} of {n} {what}', offset + done, total) if progress else None
        )

    singles = batch.map(
        _evaluate_task,
        [(Candidate((name,)), ()) for name in names],
        duration_s,
        chunk=1,
        progress=report(0, 'single effects'),
    )
    singles = rank(singles)
    # Pairs among the effects that lower the in-sample cost most.
    leaders = sorted(singles, key=lambda r: r.full.cost)[:PAIR_COUNT]
    jobs = [
        (Candidate(first.candidate.effects + second.candidate.effects), (first, second))
        for first, second in itertools.combinations(leaders, 2)
    ]
    pairs = batch.map(
        _evaluate_task, jobs, duration_s, chunk=1, progress=report(len(names), 'pairs')
    )
    return singles, rank(pairs)
