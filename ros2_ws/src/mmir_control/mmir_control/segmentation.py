"""Split the electronics module's measured acceleration into stick and slide segments.

Physics (docs/control.md): with the crank prescribing the distance K(psi) between the modules,
the electronics module's forward acceleration a1 and the slider's relative acceleration
g = d^2K/dt^2 obey, at every instant, one of three laws:

* ``STICK_1``: the electronics module sticks, a1 = 0;
* ``STICK_2``: the motor module sticks, so the electronics module moves with the slider,
  a1 = g;
* ``SLIDE``: both slide, and Coulomb friction is constant while neither reverses:
  M a1 = m2 g + F1 + F2, so a1 = beta + c g, with c = m2 / (m1 + m2) the same for the whole
  run and beta constant until a module's velocity passes zero.

Every change from one law (or one beta) to another happens when a module's velocity passes
zero, which is what makes the segments worth finding. The best segmentation is the least-squares
fit with a penalty per segment, found exactly by dynamic programming over the samples (optimal
partitioning; changepoint libraries such as ruptures do this for generic cost functions, but not
for these three physical laws with a shared slope, so it is written here). An IMU sample is the
average acceleration over its interval, so the sample in which a change happens mixes both laws:
the fit may leave one such sample out between two segments, and :func:`locate_change` places the
change inside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STICK_1 = 'stick_1'
STICK_2 = 'stick_2'
SLIDE = 'slide'
KINDS = (STICK_1, STICK_2, SLIDE)
MIN_SAMPLES = 2


@dataclass(frozen=True)
class Segment:
    """Samples [start, stop) following one law; beta (m/s^2) only for SLIDE (else 0)."""

    kind: str
    start: int
    stop: int
    beta: float

    def predicted(self, g: np.ndarray, c: float) -> np.ndarray:
        """The law's acceleration (m/s^2) for slider accelerations g."""
        if self.kind == STICK_1:
            return np.zeros_like(g)
        if self.kind == STICK_2:
            return np.asarray(g, dtype=float)
        return self.beta + c * np.asarray(g, dtype=float)


def segment(
    a: np.ndarray, g: np.ndarray, c: float, penalty: float, skip_penalty: float
) -> list[Segment]:
    """The least-cost segmentation of accelerations a (m/s^2) given slider accelerations g.

    c: the slide law's slope (mass ratio m2 / M); penalty: the cost of one more segment and
    skip_penalty that of leaving a mixed sample out, both in (m/s^2)^2 (a multiple of the noise
    variance). Every sample not left out belongs to one segment of at least MIN_SAMPLES samples.
    """
    a = np.asarray(a, dtype=float)
    g = np.asarray(g, dtype=float)
    n = a.size
    if n < MIN_SAMPLES:
        return []
    r = a - c * g
    zero = np.zeros(1)
    sq_stick_1 = np.concatenate([zero, np.cumsum(a * a)])
    sq_stick_2 = np.concatenate([zero, np.cumsum((a - g) ** 2)])
    sum_slide = np.concatenate([zero, np.cumsum(r)])
    sq_slide = np.concatenate([zero, np.cumsum(r * r)])

    best = np.full(n + 1, np.inf)
    best[0] = 0.0
    # Samples at the window's edges may be left out too (a change may fall next to the edge).
    best[1:MIN_SAMPLES] = skip_penalty * np.arange(1, MIN_SAMPLES)
    # For each end j: (start i, kind index, whether sample i - 1 was left out).
    choice = [None] * (n + 1)
    for j in range(MIN_SAMPLES, n + 1):
        starts = np.arange(0, j - MIN_SAMPLES + 1)
        kept = best[starts]
        skipped = np.where(starts >= 1, best[np.maximum(starts - 1, 0)] + skip_penalty, np.inf)
        from_skip = skipped < kept
        entry = np.where(from_skip, skipped, kept)
        length = j - starts
        slide_sum = sum_slide[j] - sum_slide[starts]
        costs = (
            np.vstack(
                [
                    sq_stick_1[j] - sq_stick_1[starts],
                    sq_stick_2[j] - sq_stick_2[starts],
                    sq_slide[j] - sq_slide[starts] - slide_sum * slide_sum / length,
                ]
            )
            + entry
            + penalty
        )
        kind, index = np.unravel_index(np.argmin(costs), costs.shape)
        best[j] = costs[kind, index]
        choice[j] = (int(starts[index]), int(kind), bool(from_skip[index]))

    end = n if best[n] <= best[n - 1] + skip_penalty or choice[n - 1] is None else n - 1
    segments = []
    while end > 0 and choice[end] is not None:
        start, kind, from_skip = choice[end]
        beta = 0.0
        if KINDS[kind] == SLIDE:
            beta = float((sum_slide[end] - sum_slide[start]) / (end - start))
        segments.append(Segment(KINDS[kind], start, end, beta))
        end = start - 1 if from_skip else start
    segments.reverse()
    return segments


def locate_change(a_mixed: float, before: float, after: float) -> float:
    """Fraction (0..1) of a mixed sample's interval that followed the later law.

    a_mixed: the sample (the interval's average acceleration); before/after: what the earlier
    and the later law predict for the same interval (m/s^2). 0.5 when they do not differ.
    """
    jump = after - before
    if abs(jump) < 1e-9:
        return 0.5
    return float(min(max((a_mixed - before) / jump, 0.0), 1.0))
