"""One candidate of a diagnosis fitted as an independent task: the fit and its intervals.

A diagnosis fits every candidate effect alone, then pairs, then extensions
of an identified model; within each stage the fits do not depend on each
other, so each is a task of a batch (mmir_sim.batch) that needs only the
campaign and its splits (shared with every worker once) and returns the
fitted Score, its Uncertainty and the model runs it took. Each task
replays with an Evaluator of its own: the evaluator's memory only lasts
one fit (fitting.fit_effect forgets it at the start and the end), so the
numbers are those of one evaluator doing the fits one after another.
"""

from __future__ import annotations

from dataclasses import dataclass

from .campaign import EffectFit
from .fitting import Evaluator, Score, fit_effect, refit_jointly
from .intervals import Uncertainty, parameter_uncertainty


@dataclass
class FitJob:
    """Fit effect `name` on top of the effects `fixed`, then its intervals.

    refit_below_m: held-out RMSE (m) under which the pair is refined jointly (None: never).
    """

    fixed: list[EffectFit]
    name: str
    refit_below_m: float | None = None


@dataclass
class Fitted:
    """A fitted model, the uncertainty of its values, and the model runs both took."""

    score: Score
    uncertainty: Uncertainty
    replays: int


def run_fit_job(job: FitJob, data: tuple) -> Fitted:
    """The task: data is (campaign, splits)."""
    evaluator = Evaluator(*data)
    score = fit_effect(evaluator, job.fixed, job.name)
    if job.refit_below_m is not None and score.heldout_rmse_m < job.refit_below_m:
        score = refit_jointly(evaluator, score.effects)
    uncertainty = parameter_uncertainty(evaluator, score)
    return Fitted(score, uncertainty, evaluator.replays)
