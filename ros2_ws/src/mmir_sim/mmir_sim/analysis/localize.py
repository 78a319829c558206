"""Where the model fails: the residual by gait phase, stroke, module, direction, stick/slip.

Every gait cycle is replayed from the measured state one cycle before it
(the extra cycle lets the restart settle), so each cycle's residual is what
the model gets wrong in that cycle alone. Residuals are resolved in each
module's own frame: longitudinal (forward positive), transverse (left
positive) and yaw (left positive). A cycle's contraction stroke is its first
half (crank angle 0 to pi, the modules drawing together), the expansion
stroke its second half.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import layout as L
from .replay import STEPS_PER_SAMPLE, Replay, Replayer, cycle_segments
from .runs import Run

MODULES = ('electronics', 'motor')
DIRECTIONS = ('longitudinal', 'transverse', 'yaw')
STROKES = ('contraction', 'expansion')
PHASE_BINS = 24
ENDPOINT_SAMPLES = 2      # samples averaged at each end of a stroke
YAW_LEVER_M = 0.05        # a yaw residual of 1 rad weighs like 50 mm (about a module's reach)
MIN_SIGNIFICANCE = 5.0    # standard errors for a stroke residual to count
TIE = 0.25                # relative weight within which two modules' residuals tie
REPLAYS = 2               # replays of the run one localisation takes (two offset sets)


@dataclass
class StrokeResidual:
    """Mean residual per cycle over one stroke of one module in one direction."""

    stroke: str
    module: str
    direction: str
    mean: float           # m per cycle (rad per cycle for yaw)
    standard_error: float
    cycles: int
    anchor_share: float   # share of the stroke the model has this module stuck lengthwise

    @property
    def significance(self) -> float:
        """|mean| in standard errors."""
        return abs(self.mean) / self.standard_error if self.standard_error > 0 else 0.0


@dataclass
class Localization:
    """The residual broken down; all arrays are means over cycles.

    strokes: one StrokeResidual per stroke, module and direction.
    phase_bins_rad: centres of the crank-angle bins; phase_residual[module][direction]:
    the residual since the cycle start at those phases (m, or rad).
    slip_rates[module]: mean residual growth (m/s, longitudinal) while the model
    says that module sticks or slides.
    """

    strokes: list[StrokeResidual]
    phase_bins_rad: np.ndarray
    phase_residual: dict
    slip_rates: dict
    summary: str

    def largest(self) -> StrokeResidual:
        """The stroke residual that stands out most (size times significance).

        The slider ties the modules' lengthwise motion within a stroke, so both
        show nearly the same lengthwise residual; of two within TIE of each
        other it names the module that should have been anchoring.
        """
        def weight(s):
            scale = YAW_LEVER_M if s.direction == 'yaw' else 1.0
            return abs(s.mean) * scale * min(s.significance, 10.0)
        top = max(self.strokes, key=weight)
        twins = [s for s in self.strokes if s.stroke == top.stroke
                 and s.direction == top.direction and s.module != top.module
                 and weight(s) >= (1.0 - TIE) * weight(top)]
        if twins and twins[0].anchor_share > top.anchor_share:
            return twins[0]
        return top


def _frame_residuals(run: Run, replay: Replay) -> dict:
    """Residuals of each module in its own frame: {module: (n, 3)}."""
    traj = run.trajectory
    measured = traj.poses()
    out = {}
    for k, module in enumerate(MODULES):
        x, y, phi = (3 * k, 3 * k + 1, 3 * k + 2)
        heading = replay.poses[:, phi]
        dx = measured[:, x] - replay.poses[:, x]
        dy = measured[:, y] - replay.poses[:, y]
        longitudinal = np.cos(heading) * dx + np.sin(heading) * dy
        transverse = -np.sin(heading) * dx + np.cos(heading) * dy
        yaw = np.unwrap(measured[:, phi]) - np.unwrap(np.nan_to_num(heading))
        yaw = yaw - 2 * np.pi * np.round(yaw / (2 * np.pi))
        out[module] = np.column_stack([longitudinal, transverse, yaw])
    return out


def _describe(s: StrokeResidual) -> str:
    size_mm = abs(s.mean) * 1000.0
    if s.direction == 'longitudinal':
        what = (f'slips back {size_mm:.1f} mm per cycle more' if s.mean < 0
                else f'moves forward {size_mm:.1f} mm per cycle more')
    elif s.direction == 'transverse':
        side = 'left' if s.mean > 0 else 'right'
        what = f'drifts {size_mm:.1f} mm per cycle more to the {side}'
    else:
        side = 'left' if s.mean > 0 else 'right'
        what = f'turns {math.degrees(abs(s.mean)):.2f} deg per cycle more to the {side}'
    return f'during {s.stroke} the {s.module} module {what} than the model predicts'


def localize(run: Run, params, effects=(),
             steps_per_sample: int = STEPS_PER_SAMPLE) -> Localization:
    """Break down the residual of the model (params + effects) on a run."""
    # Two-cycle segments, restarted at rest at the first cycle's start, scored over the
    # second: the first lets the restart's transient die out. Each cycle is analysed in
    # the segment whose second cycle it is.
    segments = cycle_segments(run, 2, overlap=1)
    t = run.t
    n_cycles = run.cycle_starts.size - 1
    residuals = {module: np.full((t.size, 3), np.nan) for module in MODULES}
    replay = Replay(np.full((t.size, 6), np.nan), np.full((t.size, L.N_CONTACTS), -1, np.int8),
                    np.full(t.size, np.nan), np.full(t.size, -1))
    for number, start in enumerate(range(REPLAYS)):
        chosen = segments[start::REPLAYS]
        if not chosen:
            continue
        part = Replayer(run, chosen, steps_per_sample).replay(params, effects)
        frame = _frame_residuals(run, part)
        for first, _ in chosen:
            k = int(np.searchsorted(run.cycle_starts, first + 1e-9))
            if k + 1 > n_cycles:
                continue
            lo = int(np.searchsorted(t, run.cycle_starts[k]))
            hi = int(np.searchsorted(t, run.cycle_starts[k + 1], side='right'))
            for module in MODULES:
                residuals[module][lo:hi] = frame[module][lo:hi]
            replay.poses[lo:hi] = part.poses[lo:hi]
            replay.modes[lo:hi] = part.modes[lo:hi]
            replay.crank_angle[lo:hi] = np.mod(part.crank_angle[lo:hi], 2 * np.pi)
            replay.segment[lo:hi] = number
    per_cycle = {(stroke, module, d): [] for stroke in STROKES for module in MODULES
                 for d in range(3)}
    anchored = {(stroke, module): [] for stroke in STROKES for module in MODULES}
    bins = np.linspace(0.0, 2.0 * np.pi, PHASE_BINS + 1)
    folded = {module: np.zeros((PHASE_BINS, 3)) for module in MODULES}
    counts = np.zeros(PHASE_BINS)
    for k in range(n_cycles):
        lo = int(np.searchsorted(t, run.cycle_starts[k]))
        hi = int(np.searchsorted(t, run.cycle_starts[k + 1], side='right'))
        psi = replay.crank_angle[lo:hi]
        if hi - lo < 4 * ENDPOINT_SAMPLES or np.isnan(psi).any():
            continue
        psi = np.unwrap(psi)
        psi = psi - psi[0]
        mid = lo + int(np.argmin(np.abs(psi - np.pi)))
        for k_module, module in enumerate(MODULES):
            stuck = replay.modes[lo:hi, 2 * k_module] == L.STICK
            anchored[('contraction', module)].append(stuck[:mid - lo].mean())
            anchored[('expansion', module)].append(stuck[mid - lo:].mean())
            r = residuals[module]
            start = r[lo:lo + ENDPOINT_SAMPLES].mean(axis=0)
            middle = r[mid - ENDPOINT_SAMPLES // 2:mid + ENDPOINT_SAMPLES // 2 + 1].mean(axis=0)
            end = r[hi - ENDPOINT_SAMPLES:hi].mean(axis=0)
            for d in range(3):
                per_cycle[('contraction', module, d)].append(middle[d] - start[d])
                per_cycle[('expansion', module, d)].append(end[d] - middle[d])
            index = np.clip(np.digitize(np.mod(psi, 2 * np.pi), bins) - 1, 0, PHASE_BINS - 1)
            np.add.at(folded[module], index, r[lo:hi] - start)
        np.add.at(counts, np.clip(np.digitize(np.mod(psi, 2 * np.pi), bins) - 1, 0,
                                  PHASE_BINS - 1), 1)
    strokes = []
    for (stroke, module, d), values in per_cycle.items():
        values = np.array(values)
        if values.size < 2:
            continue
        strokes.append(StrokeResidual(stroke, module, DIRECTIONS[d], float(values.mean()),
                                      float(values.std(ddof=1) / math.sqrt(values.size)),
                                      values.size,
                                      float(np.mean(anchored[(stroke, module)]))))
    phase = {module: {DIRECTIONS[d]: folded[module][:, d] / np.maximum(counts, 1)
                      for d in range(3)} for module in MODULES}
    slip_rates = {}
    dt = float(np.median(np.diff(t)))
    for k, module in enumerate(MODULES):
        growth = np.gradient(residuals[module][:, 0], dt)
        contact = replay.modes[:, 2 * k]
        slip_rates[module] = {
            name: float(np.nanmean(growth[contact == mode])) if np.any(contact == mode)
            else math.nan
            for name, mode in (('stick', L.STICK), ('slide_forward', L.SLIDE_POS),
                               ('slide_backward', L.SLIDE_NEG))}
    result = Localization(strokes, 0.5 * (bins[:-1] + bins[1:]), phase, slip_rates, '')
    if strokes:
        top = result.largest()
        # Below half the tracking noise per cycle a stroke residual is the restart's
        # own imprecision, not a physical effect.
        floor = 0.5 * run.noise_m / (YAW_LEVER_M if top.direction == 'yaw' else 1.0)
        if abs(top.mean) < floor or top.significance < MIN_SIGNIFICANCE:
            result.summary = ('no stroke residual stands out: the largest, '
                              + _describe(top) + ', is within the tracking noise')
        else:
            result.summary = (_describe(top) + f' ({top.significance:.0f} standard errors '
                              f'over {top.cycles} cycles)')
    return result
