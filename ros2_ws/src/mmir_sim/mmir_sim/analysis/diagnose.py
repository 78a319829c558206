"""Which physical effect is missing? Fit every candidate, rank, select, build the ladder.

Each candidate effect is fitted to the first part of the run (see fitting)
and scored on the held-out rest. A candidate is accepted when it lowers the
held-out position RMSE by at least MIN_HELDOUT_GAIN and the Bayesian
information criterion of the fit by more than BIC_MARGIN: the first guards
against a fit that only memorises the fitted part, the second against extra
parameters that buy too little. Accepted effects are added greedily, each
refitted on top of those already chosen, giving the error ladder. The result
says how much of the model error (the held-out RMSE above the tracking-noise
floor) the chosen effects leave unexplained.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ..model import Effect, effect_names
from .compare import compare
from .fitting import Score, fit_effect, score, split_run
from .localize import REPLAYS as LOCALIZE_REPLAYS
from .localize import Localization, localize
from .runs import Run

MIN_HELDOUT_GAIN = 0.15     # relative drop of the held-out RMSE an effect must bring
BIC_MARGIN = 10.0           # ... and of the BIC ("very strong" evidence, Kass & Raftery)
SECOND_ROUND_CANDIDATES = 3
UNEXPLAINED_WARNING = 0.25  # share of the model error left that is worth a warning
NEAR_NOISE = 2.0            # a base model within this many noise floors has nothing to explain


def _effect_params(effect: Effect) -> dict:
    return {name: float(value) for name, value in effect.values.items()}


@dataclass
class Candidate:
    """One effect fitted on top of the base model."""

    effect: str
    score: Score
    delta_bic: float
    accepted: bool

    def as_dict(self) -> dict:
        """The JSON form."""
        return {'effect': self.effect, 'params': _effect_params(self.score.effects[-1]),
                'heldout_rmse_position_m': self.score.heldout_rmse_m,
                'fit_rmse_position_m': self.score.fit_rmse_m,
                'delta_bic': self.delta_bic, 'accepted': self.accepted,
                'model_runs': self.score.evaluations}


@dataclass
class Diagnosis:
    """Everything diagnose found, ready for JSON, printing and the report."""

    run: Run
    baseline: Score
    baseline_rmse_m: float
    ranking: list[Candidate]
    ladder: list[Score]
    localization_before: Localization
    localization_after: Localization
    model_runs: int
    seconds: float
    notes: list[str] = field(default_factory=list)

    @property
    def noise_floor_m(self) -> float:
        """Position RMSE that tracking noise alone gives (m, planar per module)."""
        return math.sqrt(2.0) * self.run.noise_m

    def model_error_m(self, rmse_m: float) -> float:
        """The part of an RMSE above the noise floor (m)."""
        return math.sqrt(max(rmse_m ** 2 - self.noise_floor_m ** 2, 0.0))

    @property
    def selected(self) -> list[Effect]:
        """The effects diagnose recommends adding, fitted."""
        return self.ladder[-1].effects

    @property
    def unexplained_fraction(self) -> float:
        """Share of the base model's error (above noise) the selection leaves."""
        before = self.model_error_m(self.baseline.heldout_rmse_m)
        if before == 0.0:
            return 0.0
        return self.model_error_m(self.ladder[-1].heldout_rmse_m) / before

    def summary_lines(self) -> list[str]:
        """A plain-language account."""
        lines = [f'baseline: held-out position RMSE {self.baseline.heldout_rmse_m * 1000:.2f} '
                 f'mm (tracking noise alone gives {self.noise_floor_m * 1000:.2f} mm)',
                 f'where the base model fails: {self.localization_before.summary}']
        top = self.ranking[0]
        lines.append(f'best candidate: {top.effect} '
                     f'({_format_params(top.score.effects[-1])}), held-out '
                     f'{top.score.heldout_rmse_m * 1000:.2f} mm, delta BIC {top.delta_bic:+.0f}'
                     f'{"" if top.accepted else " (not accepted)"}')
        if not self.selected:
            if self.baseline.heldout_rmse_m < NEAR_NOISE * self.noise_floor_m:
                lines.append(f'selected: none; the base model is within {NEAR_NOISE:g} times '
                             'the tracking noise on the held-out cycles: nothing to explain')
            else:
                lines.append('selected: none; no candidate explains the residual: the missing '
                             'effect is not in the catalogue (see where the model fails above)')
            return lines + self.notes
        names = ', '.join(f'{e.name} ({_format_params(e)})' for e in self.selected)
        lines.append(f'selected: {names}')
        left = self.unexplained_fraction
        final = self.ladder[-1].heldout_rmse_m
        if left > UNEXPLAINED_WARNING:
            lines.append(f'not fully explained: the selection leaves {left:.0%} of the model '
                         f'error ({self.model_error_m(final) * 1000:.2f} of '
                         f'{self.model_error_m(self.baseline.heldout_rmse_m) * 1000:.2f} mm '
                         f'above noise); what remains: {self.localization_after.summary}')
        else:
            lines.append(f'explained: held-out RMSE {final * 1000:.2f} mm, '
                         f'{final / self.baseline.heldout_rmse_m:.0%} of the baseline; '
                         f'{left:.0%} of the model error above noise is left')
        return lines + self.notes

    def as_dict(self) -> dict:
        """The JSON written by mmir-model diagnose --json."""
        return {
            'run': self.run.source,
            'robot': self.run.params.robot, 'surface': self.run.params.surface,
            'baseline': {'rmse_position_m': self.baseline_rmse_m,
                         'heldout_rmse_position_m': self.baseline.heldout_rmse_m,
                         'fit_rmse_position_m': self.baseline.fit_rmse_m,
                         'noise_floor_m': self.noise_floor_m},
            'ranking': [c.as_dict() for c in self.ranking],
            'selected': [e.name for e in self.selected],
            'selected_params': {e.name: _effect_params(e) for e in self.selected},
            'ladder': [{'effects': [e.name for e in s.effects],
                        'params': {e.name: _effect_params(e) for e in s.effects},
                        'heldout_rmse_position_m': s.heldout_rmse_m,
                        'fit_rmse_position_m': s.fit_rmse_m} for s in self.ladder],
            'unexplained_fraction': self.unexplained_fraction,
            'localization': {
                'before': self.localization_before.summary,
                'after': self.localization_after.summary,
                'strokes': [vars(s) for s in self.localization_before.strokes]},
            'summary': self.summary_lines(),
            'model_runs': self.model_runs,
            'seconds': self.seconds,
        }


def _format_params(effect: Effect) -> str:
    return ', '.join(f'{k}={v:.4g}' for k, v in effect.values.items())


def _accepts(new: Score, current: Score) -> tuple[bool, float]:
    delta_bic = new.bic - current.bic
    gain = 1.0 - new.heldout_rmse_m / current.heldout_rmse_m
    return gain >= MIN_HELDOUT_GAIN and delta_bic < -BIC_MARGIN, delta_bic


def diagnose(run: Run, candidates: list[str] | None = None, max_effects: int = 3,
             progress=None) -> Diagnosis:
    """Fit, rank and select effects for a run; progress(message) reports as it goes."""
    started = time.perf_counter()
    candidates = candidates or effect_names()
    params = run.params
    split = split_run(run)
    baseline = score(split, params, [])
    runs = 1
    ranking = []
    for number, name in enumerate(candidates, start=1):
        if progress:
            progress(f'fitting {name} ({number}/{len(candidates)})')
        result = fit_effect(split, params, [], name)
        runs += result.evaluations
        accepted, delta_bic = _accepts(result, baseline)
        ranking.append(Candidate(name, result, delta_bic, accepted))
    ranking.sort(key=lambda c: (c.score.heldout_rmse_m, c.delta_bic))
    ladder = [baseline]
    first = next((c for c in ranking if c.accepted), None)
    if first is not None:
        ladder.append(first.score)
        chosen = {first.effect}
        while len(ladder) - 1 < max_effects:
            current = ladder[-1]
            best = None
            for c in [c for c in ranking if c.effect not in chosen][:SECOND_ROUND_CANDIDATES]:
                if progress:
                    progress(f'fitting {c.effect} on top of '
                             f'{", ".join(e.name for e in current.effects)}')
                result = fit_effect(split, params, current.effects, c.effect)
                runs += result.evaluations
                if _accepts(result, current)[0] and (
                        best is None or result.heldout_rmse_m < best.heldout_rmse_m):
                    best = result
            if best is None:
                break
            ladder.append(best)
            chosen.add(best.effects[-1].name)
    if progress:
        progress('localising the residual')
    diagnosis = Diagnosis(
        run=run, baseline=baseline, baseline_rmse_m=compare(run, params).rmse_position_m,
        ranking=ranking, ladder=ladder,
        localization_before=localize(run, params),
        localization_after=localize(run, params, ladder[-1].effects),
        model_runs=runs + 1 + 2 * LOCALIZE_REPLAYS, seconds=0.0)
    diagnosis.seconds = time.perf_counter() - started
    return diagnosis
