"""Choose the crank frequency from the slip estimates alone (no ROS, not told the surface).

The robot advances at most one stroke (2 r) per crank cycle; what it loses is slip, and slip
grows with the crank frequency, because the slider's inertial forces grow with its square until
they exceed the anchoring module's friction. So the distance per cycle d(f) is the stroke up
to a frequency that depends on the floor and falls beyond it, and the speed d(f) f rises with f
until slip takes over. The adapter measures d at the frequencies it tries (from SlipEstimate)
and searches:

* ``efficiency`` (distance per cycle, the paper's power efficiency): the fastest frequency whose
  distance per cycle is within ``efficiency_tolerance`` of the best (the stroke, or more if
  measured). From a frequency that slips, the next try is the frequency scaled by the
  efficiency it measured (slip-free onset, roughly), never below a quarter of it; then
  bisection (geometric) between the best good and the lowest bad frequency until they are
  within ``resolution`` of each other.
* ``max_speed``: the frequency of the highest speed. A ladder halving the frequency from the
  operator's, cut short where even a slip-free cycle (the stroke times the frequency) could
  not beat the best speed measured, then one geometric step either side of the best.

A frequency's objective is the mean over its valid cycles in ``measure_s`` (at least one),
after ``settle_s`` for the gait to settle. Once settled, a change of the objective by more
than ``retune_change`` (another floor) starts a new search, as does a change of the ceiling.
The search is written here: it is a few lines of bracketing on a noisy, expensive (seconds per
point) function of one variable, for which a general optimiser would spend too many probes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

MAX_SPEED, EFFICIENCY = 'max_speed', 'efficiency'
TARGETS = (MAX_SPEED, EFFICIENCY)
WAITING, SEARCHING, SETTLED = 'waiting', 'searching', 'settled'
SAME_FREQUENCY = 0.03  # a cycle counts for a probe if its frequency is this close (relative)
WATCH_CYCLES = 5  # cycles whose median is watched once settled


@dataclass(frozen=True)
class AdapterConfig:
    """Settings of the adapter (see the node's parameters)."""

    target: str = MAX_SPEED
    min_crank_hz: float = 0.3
    max_crank_hz: float = 6.0
    efficiency_tolerance: float = 0.05
    resolution: float = 1.4
    settle_s: float = 0.3
    measure_s: float = 0.3
    retune_change: float = 0.25

    def __post_init__(self):
        if self.target not in TARGETS:
            raise ValueError(f'target: must be one of {", ".join(TARGETS)}, got {self.target!r}')
        checks = {
            'min_crank_hz': self.min_crank_hz > 0.0,
            'max_crank_hz': self.min_crank_hz <= self.max_crank_hz,
            'efficiency_tolerance': 0.0 < self.efficiency_tolerance < 1.0,
            'resolution': self.resolution > 1.0,
            'settle_s': self.settle_s >= 0.0,
            'measure_s': self.measure_s >= 0.0,
            'retune_change': self.retune_change > 0.0,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (math.isfinite(value) and ok):
                raise ValueError(f'{name}: out of range, got {value}')


@dataclass(frozen=True)
class CycleMeasure:
    """What the adapter reads of a slip estimate: time (s), crank Hz, duration, d, stroke (m)."""

    t_end_s: float
    crank_hz: float
    duration_s: float
    distance_m: float
    stroke_m: float
    valid: bool


@dataclass
class _Probe:
    crank_hz: float
    since_s: float
    values: list = field(default_factory=list)
    first_s: float | None = None


class GaitAdapter:
    """Searches the crank frequency; feed it the operator's command and each cycle's estimate."""

    def __init__(self, config: AdapterConfig | None = None):
        self.config = config or AdapterConfig()
        self.phase = WAITING
        self.ceiling_hz = 0.0
        self.crank_hz = 0.0
        self.reason = 'waiting for the operator to start the crank'
        self.results: dict[float, float] = {}  # frequency -> objective, this search
        self.stroke_m = math.nan
        self.settled_objective = math.nan
        self._probe: _Probe | None = None
        self._settled_hz: float | None = None
        self._watch: list = []
        self._now = 0.0

    # ------------------------------------------------------------------ inputs

    def operator(self, enable: bool, crank_hz: float, t_s: float | None = None) -> float:
        """The operator's command: enable and crank frequency (the ceiling); the new command."""
        if t_s is not None:
            self._now = t_s
        ceiling = min(max(crank_hz, 0.0), self.config.max_crank_hz) if enable else 0.0
        if not math.isfinite(ceiling):
            ceiling = 0.0
        if ceiling < self.config.min_crank_hz:
            if self.phase != WAITING:
                self.phase, self.reason = WAITING, 'the operator stopped the crank'
                self._probe = None
            self.ceiling_hz, self.crank_hz = ceiling, ceiling
            return self.crank_hz
        if self.phase == WAITING or abs(ceiling - self.ceiling_hz) > 1e-9:
            self.ceiling_hz = ceiling
            start = ceiling if self._settled_hz is None else min(self._settled_hz, ceiling)
            self._start_search(
                start,
                'operator started' if self.phase == WAITING else f'ceiling now {ceiling:.2f} Hz',
            )
        return self.crank_hz

    def on_cycle(self, cycle: CycleMeasure) -> float:
        """One cycle's estimate; returns the crank frequency to command from now on."""
        self._now = cycle.t_end_s
        if self.phase == WAITING or not cycle.valid or not cycle.duration_s > 0.0:
            return self.crank_hz
        if math.isfinite(cycle.stroke_m):
            self.stroke_m = cycle.stroke_m
        if abs(cycle.crank_hz - self.crank_hz) > SAME_FREQUENCY * self.crank_hz:
            return self.crank_hz
        value = self._objective(cycle)
        if self.phase == SETTLED:
            self._watch_settled(cycle, value)
            return self.crank_hz
        probe = self._probe
        if cycle.t_end_s - cycle.duration_s < probe.since_s + self.config.settle_s:
            return self.crank_hz
        probe.values.append(value)
        if probe.first_s is None:
            probe.first_s = cycle.t_end_s - cycle.duration_s
        if cycle.t_end_s - probe.first_s >= self.config.measure_s or len(probe.values) >= 8:
            self.results[probe.crank_hz] = sum(probe.values) / len(probe.values)
            self._next()
        return self.crank_hz

    # ------------------------------------------------------------------ search

    def _objective(self, cycle: CycleMeasure) -> float:
        if self.config.target == EFFICIENCY:
            return cycle.distance_m
        return cycle.distance_m / cycle.duration_s

    def best(self) -> tuple[float, float]:
        """(frequency, objective) of the best result of this search, or (nan, nan)."""
        if not self.results:
            return math.nan, math.nan
        f = max(self.results, key=lambda k: (self.results[k], k))
        return f, self.results[f]

    def _start_search(self, crank_hz: float, why: str) -> None:
        self.results = {}
        self.phase = SEARCHING
        self._try(crank_hz, f'{why}: trying {crank_hz:.2f} Hz')

    def _try(self, crank_hz: float, reason: str) -> None:
        crank_hz = min(max(crank_hz, self.config.min_crank_hz), self.ceiling_hz)
        self.crank_hz = crank_hz
        self._probe = _Probe(crank_hz, self._now)
        self.reason = reason

    def _settle(self, crank_hz: float, reason: str) -> None:
        self.phase = SETTLED
        self.crank_hz = crank_hz
        self._settled_hz = crank_hz
        self.settled_objective = self.results.get(crank_hz, math.nan)
        self._watch = []
        self._probe = None
        self.reason = reason

    def _next(self) -> None:
        if self.config.target == EFFICIENCY:
            self._next_efficiency()
        else:
            self._next_speed()

    def _untried(self, crank_hz: float) -> bool:
        return all(abs(crank_hz - f) > 0.02 * f for f in self.results)

    def _next_efficiency(self) -> None:
        cfg = self.config
        reference = max(
            [self.stroke_m if math.isfinite(self.stroke_m) else 0.0, *self.results.values()]
        )
        good = {
            f for f, d in self.results.items() if d >= (1.0 - cfg.efficiency_tolerance) * reference
        }
        bad = set(self.results) - good
        lowest = min(self.results)
        if not good:
            if lowest <= cfg.min_crank_hz * (1.0 + 1e-9):
                f, _ = self.best()
                self._settle(
                    f,
                    f'no frequency down to {lowest:.2f} Hz keeps the distance per '
                    f'cycle within {cfg.efficiency_tolerance:.0%} of '
                    f'{reference * 1e3:.1f} mm: settled at the best, {f:.2f} Hz',
                )
                return
            ratio = max(self.results[lowest], 0.0) / reference
            guess = max(lowest * ratio, lowest / 4.0, cfg.min_crank_hz)
            self._try(
                guess,
                f'{lowest:.2f} Hz gives {ratio:.0%} of the stroke per cycle: '
                f'trying {guess:.2f} Hz',
            )
            return
        top_good = max(good)
        above = [f for f in bad if f > top_good]
        if not above or min(above) / top_good <= cfg.resolution:
            self._settle(
                top_good,
                f'{top_good:.2f} Hz keeps {self.results[top_good] * 1e3:.1f}'
                f' mm per cycle, within {cfg.efficiency_tolerance:.0%} of the best',
            )
            return
        middle = math.sqrt(top_good * min(above))
        self._try(
            middle,
            f'good at {top_good:.2f} Hz, slipping at {min(above):.2f} Hz: trying {middle:.2f} Hz',
        )

    def _next_speed(self) -> None:
        cfg = self.config
        best_f, best_v = self.best()
        stroke = self.stroke_m if math.isfinite(self.stroke_m) else math.inf
        tried = sorted(self.results)
        lowest = tried[0]
        # The ladder: halve while a slip-free cycle at half the frequency could still be faster.
        half = max(lowest / 2.0, cfg.min_crank_hz)
        if lowest > cfg.min_crank_hz * 1.001 and stroke * half > best_v and self._untried(half):
            self._try(
                half, f'best {best_v * 1e3:.1f} mm/s at {best_f:.2f} Hz: trying {half:.2f} Hz'
            )
            return
        # One geometric step either side of the best, where it could still be better.
        index = tried.index(best_f)
        for neighbour in (
            tried[index + 1] if index + 1 < len(tried) else None,
            tried[index - 1] if index > 0 else None,
        ):
            if (
                neighbour is None
                or max(best_f, neighbour) / min(best_f, neighbour) <= cfg.resolution
            ):
                continue
            middle = math.sqrt(best_f * neighbour)
            if self._untried(middle) and stroke * middle > best_v:
                self._try(
                    middle,
                    f'best {best_v * 1e3:.1f} mm/s at {best_f:.2f} Hz: trying {middle:.2f} Hz',
                )
                return
        self._settle(best_f, f'{best_f:.2f} Hz is the fastest found: {best_v * 1e3:.1f} mm/s')

    def _watch_settled(self, cycle: CycleMeasure, value: float) -> None:
        """Start over when the objective at the settled frequency moves (another floor).

        The median of the last WATCH_CYCLES cycles is compared with the settled value; the
        change is measured against a slip-free cycle's objective (the stroke, or the stroke
        times the frequency), so a near-zero objective does not make every wobble a change.
        """
        self._watch = [*self._watch[-(WATCH_CYCLES - 1) :], value]
        if len(self._watch) < WATCH_CYCLES:
            return
        recent = sorted(self._watch)[WATCH_CYCLES // 2]
        if not math.isfinite(self.settled_objective):
            self.settled_objective = recent
            return
        ideal = self.stroke_m * (1.0 if self.config.target == EFFICIENCY else cycle.crank_hz)
        if not math.isfinite(ideal):
            ideal = abs(self.settled_objective)
        if abs(recent - self.settled_objective) > self.config.retune_change * ideal:
            self._start_search(
                self.ceiling_hz,
                f'objective moved from '
                f'{self.settled_objective:.4g} to {recent:.4g} at '
                f'{self.crank_hz:.2f} Hz',
            )
