"""Fit an effect's parameters to part of a run and score it on the part it did not see.

The run's gait cycles are split: the first fit_fraction of them are replayed
in one piece from the start of the run, and scored over windows of a few
cycles, each relative to its value at the window's start (see replay): the
sum of squared residuals is the objective. Windows restarted from the
measured state at each window were tried first; their restarts from rest
bias the objective where the robot is not quite at rest at a cycle start
(kinetic friction below static made it prefer a wrong Stribeck law over the
true one), which one continuous replay avoids. The remaining cycles are held
out: the model runs on from the start of the run through them, as a forecast
from what it was fitted on, and its position RMSE over the held-out cycles is
what the candidates are ranked by.

The objective is not convex in the parameters (narrow basins, side dips), so
every fit starts from a coarse grid over the parameter's bounds, refines the
best few grid points with bounded least squares on the windows, and polishes
each result on the fitted part scored as a whole, which pins the parameters
down more sharply; the lowest polished point is the fit.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..model import Effect, ModelParameters
from ..model.effects import effect_class
from .replay import STEPS_PER_SAMPLE, Replayer, cycle_segments, whole_run_segment
from .runs import Run

GRID_POINTS = {1: 25, 2: 9, 3: 5}    # grid points per parameter, by number of parameters
STARTS = 3                          # best grid points refined


@dataclass
class Split:
    """How a run is divided into fitted windows and a held-out stretch.

    fit: the fitted part scored over windows; fit_whole: the fitted part
    scored as a whole, for the final polish of a fit; whole: the whole run in
    one piece, scored from heldout_from_s (s) on.
    """

    fit: Replayer
    fit_whole: Replayer
    whole: Replayer
    heldout_from_s: float
    fit_cycles: int
    heldout_cycles: int


def split_run(run: Run, fit_fraction: float = 0.6, cycles_per_window: int = 5,
              steps_per_sample: int = STEPS_PER_SAMPLE) -> Split:
    """Windows over the first fit_fraction of the cycles, the rest held out."""
    n_cycles = run.cycle_starts.size - 1
    boundary = min(max(2, round(fit_fraction * n_cycles)), n_cycles - 1)
    fitted = [(float(run.cycle_starts[0]), float(run.cycle_starts[boundary]))]
    windows = cycle_segments(run, cycles_per_window, first=0, last=boundary)
    fit = Replayer(run, fitted, steps_per_sample, scored_windows=windows)
    fit_whole = Replayer(run, fitted, steps_per_sample)
    whole = Replayer(run, whole_run_segment(run), steps_per_sample)
    return Split(fit, fit_whole, whole, float(run.cycle_starts[boundary]), boundary,
                 n_cycles - boundary)


@dataclass
class Score:
    """How well one model (base parameters + effects) explains a run."""

    effects: list[Effect]
    fit_rss_m2: float
    n_residuals: int
    heldout_rmse_m: float
    evaluations: int = 0
    extra_parameters: int = 0

    @property
    def fit_rmse_m(self) -> float:
        """Position RMSE over the fitted windows (m, per module, planar)."""
        return math.sqrt(2.0 * self.fit_rss_m2 / self.n_residuals)

    @property
    def bic(self) -> float:
        """Bayesian information criterion of the fit (Gaussian residuals)."""
        n = self.n_residuals
        return n * math.log(self.fit_rss_m2 / n) + self.extra_parameters * math.log(n)


def heldout_rmse(split: Split, params: ModelParameters, effects) -> float:
    """Position RMSE (m, per module, planar) over the held-out cycles."""
    run = split.whole.run
    errors = split.whole.replay(params, effects).position_errors(run)
    return float(np.sqrt(np.mean(errors[run.t >= split.heldout_from_s] ** 2)))


def score(split: Split, params: ModelParameters, effects: list[Effect],
          extra_parameters: int = 0) -> Score:
    """Score a model without fitting anything."""
    residuals = split.fit.residual_vector(params, effects)
    return Score(list(effects), float(residuals @ residuals), residuals.size,
                 heldout_rmse(split, params, effects), 1, extra_parameters)


class _Coordinates:
    """Maps each parameter of an effect to z in [0, 1] for the grid and the optimiser.

    Bounds spanning decades map geometrically; bounds from zero map as
    upper (R^z - 1) / (R - 1), linear near zero and geometric above, so a grid
    resolves small plays and compliances as finely as large ones; others linearly.
    """

    SPAN = 100.0

    def __init__(self, specs):
        self.lower = np.array([p.lower for p in specs])
        self.upper = np.array([p.upper for p in specs])
        self.geometric = (self.lower > 0.0) & (self.upper > 20.0 * self.lower)
        self.from_zero = (self.lower == 0.0) & (self.upper > 0.0)
        self.ratio = np.where(self.geometric, self.upper / np.where(self.geometric, self.lower,
                                                                    1.0), 1.0)

    def to_values(self, z: np.ndarray) -> np.ndarray:
        z = np.clip(z, 0.0, 1.0)
        values = self.lower + z * (self.upper - self.lower)
        values = np.where(self.geometric, self.lower * self.ratio ** z, values)
        values = np.where(self.from_zero, self.upper * np.expm1(z * np.log(self.SPAN))
                          / (self.SPAN - 1.0), values)
        return np.clip(values, self.lower, self.upper)

    def to_z(self, values: np.ndarray) -> np.ndarray:
        z = (values - self.lower) / (self.upper - self.lower)
        g = self.geometric
        z[g] = np.log(np.maximum(values[g], self.lower[g]) / self.lower[g]) / np.log(self.ratio[g])
        f = self.from_zero
        z[f] = np.log1p(np.maximum(values[f], 0.0) / self.upper[f] * (self.SPAN - 1.0)) \
            / np.log(self.SPAN)
        return np.clip(z, 0.0, 1.0)


def fit_effect(split: Split, params: ModelParameters, fixed: list[Effect], name: str,
               progress=None) -> Score:
    """Fit the parameters of effect `name` on top of the fixed effects.

    Returns the Score of the fitted model (fixed effects + the fitted one last).
    progress(message) is called now and then for long fits.
    """
    cls = effect_class(name)
    specs = cls.parameters
    coords = _Coordinates(specs)
    names = [p.name for p in specs]
    evaluations = 0

    def effect_at(z):
        return cls(**dict(zip(names, coords.to_values(np.asarray(z, dtype=float)),
                              strict=True)))

    def residuals(z):
        nonlocal evaluations
        evaluations += 1
        return split.fit.residual_vector(params, [*fixed, effect_at(z)])

    def whole_residuals(z):
        nonlocal evaluations
        evaluations += 1
        return split.fit_whole.absolute_residual_vector(params, [*fixed, effect_at(z)])

    points = GRID_POINTS.get(len(specs), 3)
    axes = [np.linspace(0.0, 1.0, points)] * len(specs)
    neutral = coords.to_z(np.array([p.neutral for p in specs]))
    candidates = [np.array(z) for z in itertools.product(*axes)] + [neutral]
    costs = []
    for z in candidates:
        r = residuals(z)
        costs.append(float(r @ r))
    if progress:
        progress(f'{name}: grid of {len(candidates)} done, refining')
    # Refine the best few grid points on the windows, then polish each on the
    # fitted part as a whole; keep whichever ends lowest there.
    best_z, best_cost = None, np.inf
    for index in np.argsort(costs)[:STARTS]:
        start = candidates[index]
        fit = least_squares(residuals, start, bounds=(0.0, 1.0), diff_step=0.02, x_scale=0.1,
                            max_nfev=25 * len(specs), xtol=1e-4, ftol=1e-6)
        z = fit.x if 2.0 * fit.cost <= costs[index] else start
        polish = least_squares(whole_residuals, z, bounds=(0.0, 1.0), diff_step=0.005,
                               x_scale=0.02, max_nfev=12 * len(specs), xtol=1e-5, ftol=1e-8)
        if 2.0 * polish.cost < best_cost:
            best_z, best_cost = polish.x, 2.0 * polish.cost
    result = score(split, params, [*fixed, effect_at(best_z)], extra_parameters=len(specs))
    result.evaluations = evaluations + 1
    return result


def fit_named(split: Split, params: ModelParameters, names: list[str], progress=None
              ) -> tuple[list[Score], int]:
    """Fit effects one after another, each on top of those before it.

    Returns the score after each addition and the total number of model runs.
    """
    fixed: list[Effect] = []
    scores = []
    runs = 0
    for name in names:
        result = fit_effect(split, params, fixed, name, progress)
        runs += result.evaluations
        fixed = result.effects
        scores.append(result)
    return scores, runs
