"""Which physical effect is missing? Check, fit every candidate, find the rivals, select.

On one run or several of one robot (a campaign):

1. Direct checks (direct_checks) read what the runs show without fitting;
   an effect they contradict is ruled out and not fitted.
2. Every other candidate effect is fitted alone on the fitted cycles of
   every run (fitting) and scored on the held-out cycles; its parameters get
   intervals (intervals). It is accepted when it lowers the held-out RMSE by
   at least MIN_HELDOUT_GAIN, lowers the Bayesian information criterion by
   more than BIC_MARGIN, and forecasts the held-out cycles better than the
   base model by the paired test of rivals. At its neutral values an effect
   is the base model, so for a single effect this is the direct test of
   whether its fitted values are neutral; linearised intervals can be far
   too wide where two parameters trade off (a Stribeck law's).
3. Pairs: each accepted single that cannot be told apart from the best, and
   that leaves room above the noise for another effect to show, is paired
   with the PAIR_PARTNERS best other candidates, fitted on top and then
   refitted jointly; a pair is accepted over its first effect by the same
   test, must also beat its second effect alone, and its second effect's
   values must not be jointly consistent with neutral (a partner fitted at
   a 0.5 % Stribeck fall only absorbs the model's own discretisation
   error).
4. The accepted models that the held-out cycles cannot tell apart from the
   best (rivals.paired_test), less any that only add effects to another of
   them, are the rivals. One rival: identified, and selected (extended
   greedily up to max_effects when further effects pass the same test).
   Several: nothing is selected; they are listed, and the next run that
   would tell them apart is planned (plan).

The error ladder goes from the base model through the selected effects (or
the best rival's); the result says how much of the model error (the
held-out RMSE above the tracking-noise floor) is left, and where.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..batch import SerialBatch
from ..model.effects import effect_class, effect_names
from ..model.effects.base import format_value
from .campaign import Campaign, EffectFit, model_name
from .direct_checks import DirectChecks, check_runs
from .fit_tasks import FitJob, Fitted, run_fit_job, run_residual_task
from .fitting import Coordinates, Evaluator, Score, split_campaign
from .intervals import Uncertainty
from .localize import REPLAYS as LOCALIZE_REPLAYS
from .localize import Localization, pool
from .rivals import MISMATCH_SHARE, paired_test

MIN_HELDOUT_GAIN = 0.15  # relative drop of the held-out RMSE an effect must bring
BIC_MARGIN = 10.0  # ... and of the BIC ("very strong" evidence, Kass & Raftery)
PAIR_BASES = 3  # rival singles that get a partner
PAIR_PARTNERS = 3  # best other candidates tried as partners
UNEXPLAINED_WARNING = 0.25  # share of the model error left that is worth a warning
NEAR_NOISE = 2.0  # a base model within this many noise floors has nothing to explain
BOUND_SHARE = 0.02  # a value this close to a bound (share of its range) is flagged


@dataclass
class Candidate:
    """A model (one effect, or a pair) fitted on top of the base model.

    intervals: {(effect, parameter, surface or None): (low, high)}; at_bound:
    the same keys of values within BOUND_SHARE of a bound; reason: why it was
    not accepted ('' when it was).
    """

    score: Score
    delta_bic: float
    accepted: bool
    reason: str = ''
    intervals: dict = field(default_factory=dict)
    at_bound: dict = field(default_factory=dict)

    @property
    def effects(self) -> list[EffectFit]:
        """The model's effects, fitted."""
        return self.score.effects

    @property
    def names(self) -> list[str]:
        """Names of its effects."""
        return self.score.names

    @property
    def effect(self) -> str:
        """Name of the last effect (the one this candidate adds)."""
        return self.names[-1]

    def interval_dict(self, fit: EffectFit) -> dict:
        """{parameter: [low, high]} of one effect ({surface: [low, high]} per surface)."""
        out: dict = {}
        for (name, parameter, surface), (low, high) in self.intervals.items():
            if name != fit.name:
                continue
            if surface is None or len(fit.surface_values) == 1:
                out[parameter] = [low, high]
            else:
                out.setdefault(parameter, {})[surface] = [low, high]
        return out

    def bound_names(self, fit: EffectFit) -> list[str]:
        """Parameters of one effect at a bound ('name[surface]' with several surfaces)."""
        return [
            parameter
            if surface is None or len(fit.surface_values) == 1
            else f'{parameter}[{surface}]'
            for (name, parameter, surface) in self.at_bound
            if name == fit.name
        ]

    def describe(self) -> str:
        """'a (x=1 [0.9, 1.1]) + b (...)'."""
        parts = []
        for fit in self.effects:
            values = []
            for parameter, surface in fit.slots():
                label = (
                    parameter
                    if surface is None or len(fit.surface_values) == 1
                    else f'{parameter}[{surface}]'
                )
                text = f'{label}={fit.value(parameter, surface):.4g}'
                interval = self.intervals.get((fit.name, parameter, surface))
                if interval:
                    text += f' [{interval[0]:.4g}, {interval[1]:.4g}]'
                values.append(text)
            parts.append(f'{fit.name} ({", ".join(values)})')
        return ' + '.join(parts)

    def as_dict(self) -> dict:
        """The JSON form of a ranking entry."""
        fit = self.effects[-1]
        return {
            'effect': fit.name,
            'effects': self.names,
            'params': fit.as_params(),
            'heldout_rmse_position_m': self.score.heldout_rmse_m,
            'runs_heldout_rmse_position_m': self.run_rmse_m(),
            'fit_rmse_position_m': self.score.fit_rmse_m,
            'delta_bic': self.delta_bic,
            'accepted': self.accepted,
            'reason': self.reason,
            'model_runs': self.score.evaluations,
            'intervals': self.interval_dict(fit),
            'at_bound': self.bound_names(fit),
        }

    def run_rmse_m(self) -> list[float]:
        """Held-out position RMSE of each run (m)."""
        return [
            self.score.heldout.rmse_m(i)
            for i in sorted(set(self.score.heldout.cycle_run.tolist()))
        ]

    def rival_dict(self) -> dict:
        """The JSON form of a rival."""
        return {
            'effects': self.names,
            'heldout_rmse_position_m': self.score.heldout_rmse_m,
            'params': {f.name: f.as_params() for f in self.effects},
            'intervals': {f.name: self.interval_dict(f) for f in self.effects},
            'at_bound': {f.name: self.bound_names(f) for f in self.effects},
        }


@dataclass
class Diagnosis:
    """Everything diagnose found, ready for JSON, printing and the report."""

    campaign: Campaign
    baseline: Score
    baseline_rmse_m: float
    checks: DirectChecks
    ruled_out: dict
    ranking: list[Candidate]
    pairs: list[Candidate]
    rivals: list[Candidate]
    ladder: list[Score]
    run_localizations: list[tuple[Localization, Localization]]
    localization_before: Localization
    localization_after: Localization
    model_runs: int
    seconds: float
    next_run: object = None
    plan: list = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def run(self):
        """The first (for one run, the only) run."""
        return self.campaign.runs[0]

    @property
    def identified(self) -> bool:
        """Whether the runs single out one model (or nothing to add)."""
        return len(self.rivals) <= 1

    @property
    def noise_floor_m(self) -> float:
        """Position RMSE that tracking noise alone gives (m, planar per module)."""
        return self.campaign.noise_floor_m

    def model_error_m(self, rmse_m: float) -> float:
        """The part of an RMSE above the noise floor (m)."""
        return math.sqrt(max(rmse_m**2 - self.noise_floor_m**2, 0.0))

    @property
    def selected(self) -> list[EffectFit]:
        """The effects diagnose recommends adding, fitted (none when not identified)."""
        return self.ladder[-1].effects if self.identified else []

    @property
    def explaining(self) -> Score:
        """The model whose residual is 'what stays unexplained': selected, or the best rival."""
        return self.ladder[-1]

    def unexplained(self, score: Score | None = None, run: int | None = None) -> float:
        """Share of the base model's error (above noise) that a model leaves."""
        score = score or self.explaining
        before = self.model_error_m(self.baseline.heldout.rmse_m(run))
        if before == 0.0:
            return 0.0
        return self.model_error_m(score.heldout.rmse_m(run)) / before

    @property
    def unexplained_fraction(self) -> float:
        """Share of the base model's error (above noise) the selection leaves."""
        return self.unexplained()

    def _bound_lines(self, candidate: Candidate) -> list[str]:
        lines = []
        for (name, parameter, surface), side in candidate.at_bound.items():
            spec = next(p for p in effect_class(name).parameters if p.name == parameter)
            fit = next(f for f in candidate.effects if f.name == name)
            label = (
                parameter
                if surface is None or len(fit.surface_values) == 1
                else f'{parameter}[{surface}]'
            )
            value = format_value(fit.value(parameter, surface), spec.unit)
            bound = spec.lower if side == 'lower' else spec.upper
            if bound == spec.neutral and effect_class(name).neutral_is_identity:
                lines.append(
                    f'{name}: {label}={value} is at its {side} bound ({bound:g}), '
                    'its neutral value: that part of the effect is off'
                )
            else:
                lines.append(
                    f'{name}: {label}={value} is at its {side} bound '
                    f'({bound:g}): it may stand in for another effect'
                )
        return lines

    def _bic_line(self) -> list[str]:
        accepted = [c for c in self.ranking if c.accepted]
        if len(accepted) < 2:
            return []
        by_heldout = min(accepted, key=lambda c: c.score.heldout_rmse_m)
        by_bic = min(accepted, key=lambda c: c.delta_bic)
        if by_heldout is by_bic:
            return []
        return [
            f'BIC and held-out error disagree: BIC prefers {by_bic.effect} (delta BIC '
            f'{by_bic.delta_bic:+.0f} against {by_heldout.delta_bic:+.0f}), the held-out '
            f'cycles prefer {by_heldout.effect} ({by_heldout.score.heldout_rmse_m * 1000:.2f}'
            f' against {by_bic.score.heldout_rmse_m * 1000:.2f} mm)'
        ]

    def summary_lines(self) -> list[str]:
        """A plain-language account; the last line is what stays unexplained."""
        campaign = self.campaign
        lines = []
        if len(campaign.runs) > 1:
            lines.append(
                f'{len(campaign.runs)} runs, analysed jointly: '
                + '; '.join(
                    f'{campaign.label(i)} ({r.params.surface}, {r.trajectory.crank_hz.max():g} Hz)'
                    for i, r in enumerate(campaign.runs)
                )
            )
        lines.append(
            f'baseline: held-out position RMSE {self.baseline.heldout_rmse_m * 1000:.2f}'
            f' mm (tracking noise alone gives {self.noise_floor_m * 1000:.2f} mm)'
        )
        lines += [f'direct check: {line}' for line in self.ruled_out.values()]
        lines += [f'direct check: {line}' for line in self.checks.evidence()]
        lines.append(f'where the base model fails: {self.localization_before.summary}')
        if len(campaign.runs) > 1:
            for i, (before, _) in enumerate(self.run_localizations):
                lines.append(f'  {campaign.label(i)}: {before.summary}')
                lines += [
                    f'  {campaign.label(i)}, over the run: {line}' for line in before.trend_lines
                ]
        else:
            lines += [f'over the run: {line}' for line in self.run_localizations[0][0].trend_lines]
        if self.ranking:
            top = self.ranking[0]
            lines.append(
                f'best candidate: {top.describe()}, held-out '
                f'{top.score.heldout_rmse_m * 1000:.2f} mm, delta BIC '
                f'{top.delta_bic:+.0f}'
                f'{"" if top.accepted else f" (not accepted: {top.reason})"}'
            )
        lines += self._bic_line()
        shown = self.rivals or self.ranking[:1]
        for candidate in shown:
            lines += self._bound_lines(candidate)
        if not self.rivals:
            if self.baseline.heldout_rmse_m < NEAR_NOISE * self.noise_floor_m:
                lines.append(
                    f'selected: none; the base model is within {NEAR_NOISE:g} times '
                    'the tracking noise on the held-out cycles: nothing to explain'
                )
            else:
                lines.append(
                    'selected: none; no candidate explains the residual: the missing '
                    'effect is not in the catalogue (see where the model fails above)'
                )
        elif not self.identified:
            how = (
                'explain the held-out cycles equally well'
                if self.unexplained_fraction <= UNEXPLAINED_WARNING
                else 'cannot be told apart, and none of them explains the run (below)'
            )
            lines.append(
                f'selected: none; not identified: {len(self.rivals)} rivals {how} '
                '(paired test over held-out cycles, within the tracking noise and the '
                'cycle-to-cycle spread):'
            )
            lines += [
                f'  rival {n}: {c.describe()}, held-out {c.score.heldout_rmse_m * 1000:.2f} mm'
                for n, c in enumerate(self.rivals, start=1)
            ]
            if self.next_run is not None:
                lines.append(f'next run: {self.next_run.describe(self.noise_floor_m)}')
        else:
            lines.append(f'selected: {self.rivals[0].describe()}')
        lines += self.notes
        lines += self._explained_lines()
        return lines

    def _explained_lines(self) -> list[str]:
        final = self.explaining.heldout_rmse_m
        left = self.unexplained_fraction
        whose = 'the best rival' if not self.identified else 'the selection'
        lines = []
        if self.explaining.effects:
            if left > UNEXPLAINED_WARNING:
                lines.append(
                    f'not fully explained: {whose} leaves {left:.0%} of the model error '
                    f'({self.model_error_m(final) * 1000:.2f} of '
                    f'{self.model_error_m(self.baseline.heldout_rmse_m) * 1000:.2f} mm'
                    ' above noise)'
                )
            else:
                lines.append(
                    f'explained by {whose}: held-out RMSE {final * 1000:.2f} mm, '
                    f'{final / self.baseline.heldout_rmse_m:.0%} of the baseline; '
                    f'{left:.0%} of the model error above noise is left'
                )
            if len(self.campaign.runs) > 1:
                lines += [
                    f'  {self.campaign.label(i)}: held-out '
                    f'{self.explaining.heldout.rmse_m(i) * 1000:.2f} mm '
                    f'(base {self.baseline.heldout.rmse_m(i) * 1000:.2f} mm)'
                    for i in range(len(self.campaign.runs))
                ]
        lines.append(f'unexplained: {self.localization_after.summary}')
        for i, (_, after) in enumerate(self.run_localizations):
            where = f'{self.campaign.label(i)}, ' if len(self.campaign.runs) > 1 else ''
            lines += [f'unexplained, {where}over the run: {line}' for line in after.trend_lines]
        return lines

    def as_dict(self) -> dict:
        """The JSON written by mmir-model diagnose --json."""
        campaign = self.campaign
        sources = [r.source for r in campaign.runs]
        surfaces = campaign.surfaces
        final = self.explaining
        return {
            'run': sources[0] if len(sources) == 1 else sources,
            'robot': self.run.params.robot,
            'surface': surfaces[0] if len(surfaces) == 1 else surfaces,
            'surfaces': surfaces,
            'baseline': {
                'rmse_position_m': self.baseline_rmse_m,
                'heldout_rmse_position_m': self.baseline.heldout_rmse_m,
                'fit_rmse_position_m': self.baseline.fit_rmse_m,
                'noise_floor_m': self.noise_floor_m,
            },
            'direct_checks': [[c.as_dict() for c in checks] for checks in self.checks.per_run],
            'ruled_out': self.ruled_out,
            'ranking': [c.as_dict() for c in self.ranking],
            'pairs': [c.as_dict() for c in self.pairs],
            'identified': self.identified,
            'rivals': [c.rival_dict() for c in self.rivals],
            'selected': [e.name for e in self.selected],
            'selected_params': {e.name: e.as_params() for e in self.selected},
            'ladder': [
                {**s.ladder_dict(len(campaign.runs)), 'fit_rmse_position_m': s.fit_rmse_m}
                for s in self.ladder
            ],
            'unexplained_fraction': self.unexplained_fraction,
            'localization': {
                'before': self.localization_before.summary,
                'after': self.localization_after.summary,
                'strokes': [s.as_dict() for s in self.localization_before.strokes],
                'trends_before': [
                    t.as_dict() for b, _ in self.run_localizations for t in b.trends
                ],
                'trends_after': [t.as_dict() for _, a in self.run_localizations for t in a.trends],
            },
            'runs': [
                {
                    'path': run.source,
                    'surface': run.params.surface,
                    'baseline_rmse_position_m': self.baseline.heldout.rmse_m(i),
                    'heldout_rmse_position_m': final.heldout.rmse_m(i),
                    'localization': {
                        'before': before.summary,
                        'after': after.summary,
                        'trends_before': [t.as_dict() for t in before.trends],
                        'trends_after': [t.as_dict() for t in after.trends],
                    },
                }
                for i, (run, (before, after)) in enumerate(
                    zip(campaign.runs, self.run_localizations, strict=True)
                )
            ],
            'next_run': None if self.next_run is None else self.next_run.as_dict(),
            'summary': self.summary_lines(),
            'model_runs': self.model_runs,
            'seconds': self.seconds,
        }


def _neutral_within(uncertainty: Uncertainty, fit: EffectFit) -> bool:
    """Whether an effect's fitted values are jointly consistent with its neutral ones."""
    cls = effect_class(fit.name)
    if not cls.neutral_is_identity:
        return False
    specs = {p.name: p for p in cls.parameters}
    return uncertainty.contains(
        {
            (fit.name, parameter, surface): specs[parameter].neutral
            for parameter, surface in fit.slots()
        }
    )


def _at_bound(fit_values: list[EffectFit]) -> dict:
    """{(effect, parameter, surface): 'lower' or 'upper'} of values near a bound.

    Near: within BOUND_SHARE of the range in the fit's coordinates (so on a
    logarithmic scale for a range spanning decades).
    """
    out = {}
    for fit in fit_values:
        specs = {p.name: p for p in effect_class(fit.name).parameters}
        for parameter, surface in fit.slots():
            spec = specs[parameter]
            z = float(Coordinates([spec]).to_z(np.array([fit.value(parameter, surface)]))[0])
            if z <= BOUND_SHARE:
                out[(fit.name, parameter, surface)] = 'lower'
            elif z >= 1.0 - BOUND_SHARE:
                out[(fit.name, parameter, surface)] = 'upper'
    return out


class _Search:
    """The state of one diagnosis: the evaluator, the base score, the noise floor, the batch."""

    def __init__(self, campaign: Campaign, progress, batch=None):
        self.campaign = campaign
        self.evaluator = Evaluator(campaign, split_campaign(campaign))
        self.baseline = self.evaluator.score([])
        self.floor = campaign.noise_floor_m
        self.progress = progress
        self.batch = batch or SerialBatch()
        self.data = self.batch.share((campaign, self.evaluator.splits))
        self.task_replays = 0

    def fit_all(self, jobs: list[FitJob], report=None) -> list[Fitted]:
        """Every job fitted (independent tasks of the batch), in order.

        Sent costliest first, so that the last task to finish is a short one.
        """
        order = sorted(range(len(jobs)), key=lambda i: -jobs[i].expected_cost())
        done = self.batch.map(
            run_fit_job, [jobs[i] for i in order], self.data, chunk=1, progress=report
        )
        fitted = [done[order.index(i)] for i in range(len(jobs))]
        self.task_replays += sum(f.replays for f in fitted)
        return fitted

    @property
    def replays(self) -> int:
        """Model runs so far, here and in the batch's tasks."""
        return self.evaluator.replays + self.task_replays

    def room_left(self, score: Score) -> bool:
        """Whether a model leaves enough error above the noise for another effect to show.

        An added effect must lower the error by MISMATCH_SHARE of the noise
        floor (rivals.paired_test); a model closer than that to the floor is
        not worth extending.
        """
        excess = math.sqrt(max(score.heldout_rmse_m**2 - self.floor**2, 0.0))
        return excess >= MISMATCH_SHARE * self.floor

    def worse(self, better: Score, other: Score) -> bool:
        """Whether the held-out cycles say `other` forecasts worse than `better`."""
        return paired_test(better.heldout, other.heldout, self.floor).worse

    def judge(self, fitted: Fitted, over: Score, also_over: Score | None = None) -> Candidate:
        """A fitted model as a candidate: intervals, flags, and whether it beats `over`."""
        score, uncertainty = fitted.score, fitted.uncertainty
        candidate = Candidate(score, score.bic - self.baseline.bic, False)
        candidate.intervals = uncertainty.intervals
        candidate.at_bound = _at_bound(score.effects)
        gain = 1.0 - score.heldout_rmse_m / over.heldout_rmse_m
        if gain < MIN_HELDOUT_GAIN:
            candidate.reason = (
                f'lowers the held-out error by {gain:.0%}, less than {MIN_HELDOUT_GAIN:.0%}'
            )
        elif score.bic - over.bic >= -BIC_MARGIN:
            candidate.reason = f'delta BIC {score.bic - over.bic:+.0f}, not below {-BIC_MARGIN:g}'
        elif not self.worse(score, over):
            neutral = (
                ' (its neutral values)'
                if effect_class(score.effects[-1].name).neutral_is_identity
                else ''
            )
            candidate.reason = (
                f'the held-out cycles cannot tell it from {model_name(over.effects)}{neutral}'
            )
        elif also_over is not None and not self.worse(score, also_over):
            candidate.reason = (
                f'the held-out cycles cannot tell it from {model_name(also_over.effects)} alone'
            )
        elif also_over is not None and _neutral_within(uncertainty, score.effects[-1]):
            candidate.reason = (
                f"{score.effects[-1].name}'s fitted values are neutral within their uncertainty"
            )
        else:
            candidate.accepted = True
        return candidate


def _rivals(search: _Search, models: list[Candidate]) -> list[Candidate]:
    """The models the held-out cycles cannot tell from the best, without mere supersets."""
    if not models:
        return []
    best = min(models, key=lambda c: c.score.heldout_rmse_m)
    tied = [c for c in models if c is best or not search.worse(best.score, c.score)]
    kept = [c for c in tied if not any(set(o.names) < set(c.names) for o in tied)]
    return sorted(kept, key=lambda c: c.score.heldout_rmse_m)


def diagnose(
    campaign: Campaign,
    candidates: list[str] | None = None,
    max_effects: int = 3,
    progress=None,
    planner=None,
    direct_checks: bool = True,
    batch=None,
) -> Diagnosis:
    """Check, fit, rank and select effects for a campaign; progress(message, done, total).

    planner(campaign, rivals) -> list of experiments, best first, is called
    when the runs do not identify the effect. direct_checks=False fits every
    candidate, also those the direct checks rule out (they are still reported).
    batch: where the independent fits run (mmir_sim.batch; default: here,
    one after another); the results are the same either way.
    """
    started = time.perf_counter()
    report = progress or (lambda *args: None)
    candidates = candidates or effect_names()
    search = _Search(campaign, report, batch)
    checks = check_runs(campaign.runs)
    ruled_out = {
        name: line
        for name, line in checks.ruled_out.items()
        if name in candidates and direct_checks
    }
    to_fit = [name for name in candidates if name not in ruled_out]
    total = len(to_fit) + PAIR_BASES * PAIR_PARTNERS / 2 + 1
    report(f'fitting {len(to_fit)} candidates on {search.batch.workers} worker(s)', 0, total)
    fitted = search.fit_all(
        [FitJob([], name) for name in to_fit],
        lambda done, n: report(f'fitted {done} of {n} candidates', done, total),
    )
    ranking = [search.judge(f, search.baseline) for f in fitted]
    ranking.sort(key=lambda c: (c.score.heldout_rmse_m, c.delta_bic))
    accepted = [c for c in ranking if c.accepted]
    pairs = []
    if accepted:
        best = accepted[0]
        bases = [c for c in accepted if c is best or not search.worse(best.score, c.score)]
        tried = set()
        trials = []
        for base in [b for b in bases[:PAIR_BASES] if search.room_left(b.score)]:
            for partner in [c for c in ranking if c is not base][:PAIR_PARTNERS]:
                key = frozenset((base.effect, partner.effect))
                if key in tried:
                    continue
                tried.add(key)
                trials.append((base, partner))
        done = len(to_fit)
        fitted = search.fit_all(
            [
                FitJob(base.effects, partner.effect, base.score.heldout_rmse_m)
                for base, partner in trials
            ],
            lambda finished, n: report(
                f'fitted {finished} of {n} pairs', done + 0.5 * finished, total
            ),
        )
        pairs = [
            search.judge(f, base.score, partner.score)
            for (base, partner), f in zip(trials, fitted, strict=True)
        ]
        pairs.sort(key=lambda c: c.score.heldout_rmse_m)
    rivals = _rivals(search, accepted + [c for c in pairs if c.accepted])
    ladder = [search.baseline]
    if rivals:
        chosen = rivals[0]
        if len(chosen.effects) > 1:
            first = next(c for c in ranking if c.effect == chosen.names[0])
            ladder.append(first.score)
        ladder.append(chosen.score)
        if len(rivals) == 1:
            extension = _extend(search, ranking, chosen, max_effects, report)
            ladder += [c.score for c in extension]
            rivals = extension[-1:] or rivals
    report('localising the residual', total - 1, total)
    explaining = ladder[-1].effects
    runs = range(len(campaign.runs))
    items = (
        [('localize', i, []) for i in runs]
        + [('localize', i, explaining) for i in runs if explaining]
        + [('compare', i) for i in runs]
    )
    results = search.batch.map(run_residual_task, items, search.data, chunk=1)
    before = results[: len(runs)]
    after = results[len(runs) : 2 * len(runs)] if explaining else before
    run_localizations = list(zip(before, after, strict=True))
    comparisons = results[-len(runs) :]
    baseline_rmse = math.sqrt(
        sum(
            c.rmse_position_m**2 * run.t.size
            for c, run in zip(comparisons, campaign.runs, strict=True)
        )
        / sum(run.t.size for run in campaign.runs)
    )
    noise = campaign.noise_m
    diagnosis = Diagnosis(
        campaign=campaign,
        baseline=search.baseline,
        baseline_rmse_m=baseline_rmse,
        checks=checks,
        ruled_out=ruled_out,
        ranking=ranking,
        pairs=pairs,
        rivals=rivals,
        ladder=ladder,
        run_localizations=run_localizations,
        localization_before=pool([b for b, _ in run_localizations], noise),
        localization_after=pool([a for _, a in run_localizations], noise),
        model_runs=search.replays + len(campaign.runs) * (1 + 2 * LOCALIZE_REPLAYS),
        seconds=0.0,
    )
    if len(rivals) > 1 and planner is not None:
        report('planning the run that would tell the rivals apart', total - 0.5, total)
        diagnosis.plan = planner(campaign, rivals)
        diagnosis.next_run = diagnosis.plan[0] if diagnosis.plan else None
    diagnosis.seconds = time.perf_counter() - started
    return diagnosis


def _extend(
    search: _Search, ranking: list[Candidate], chosen: Candidate, max_effects: int, report
) -> list[Candidate]:
    """Further effects added greedily on top of an identified model, while they pass."""
    steps = []
    current = chosen
    while len(current.effects) < max_effects and search.room_left(current.score):
        best = None
        others = [c for c in ranking if c.effect not in current.names][:PAIR_PARTNERS]
        report(
            f'fitting {", ".join(o.effect for o in others)} on top of '
            f'{model_name(current.effects)}'
        )
        fitted = search.fit_all([FitJob(current.effects, other.effect) for other in others])
        for other, f in zip(others, fitted, strict=True):
            candidate = search.judge(f, current.score, other.score)
            if candidate.accepted and (
                best is None or f.score.heldout_rmse_m < best.score.heldout_rmse_m
            ):
                best = candidate
        if best is None:
            break
        steps.append(best)
        current = best
    return steps
