"""docs/effects_vs_paper.md: catalogue effects against the paper's measured speeds.

    ros2 run mmir_sim paper_effects --out docs/effects_vs_paper.md [--workers N]

Table II's experimental V2 column (6 Hz, six surfaces) is the only measured
speed data the paper gives: every catalogue effect (and a few pairs) fitted
across surfaces to it (speed_fit), beside the paper's own model accuracy
computed from Table II's two columns, and Section 7.2's tracking figures
beside the model with the paper's 45/55 mass split (tracking). Every number
in the page is computed here; the fits, the run-length check and the
tracking analysis run as tasks of a batch (--workers, --scheduler).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..analysis.progress import Progress
from ..batch import SerialBatch
from ..batch.options import add_batch_options, batch_from_args
from ..model import ModelParameters
from ..model.effects import effect_class
from .check import forward_speed, write_page
from .numbers import (
    EXP_V1,
    EXP_V2,
    MASS_SPLIT_PAPER,
    PAPER_PEAK_SPEED_MM_S,
    PAPER_SLIP_PERCENT,
    PAPER_TRACKING,
    SIM_V1,
    SIM_V2,
    SURFACES,
    TABLE_II_MM_S,
    accuracies,
    experimental_mm_s,
    paper_accuracy,
    relative_errors,
    zero_speed_scale_mm_s,
)
from .speed_fit import (
    CRANK_HZ,
    DURATION_S,
    PAIR_COUNT,
    ROBOT,
    CandidateReport,
    SpeedModel,
    evaluate_catalogue,
    worst,
)
from .tracking import TRACKING_WINDOW_S, tracking_task

CHECK_DURATION_S = 10.0  # the run-length check reruns each fit this long
SLIP_FLOOR_PERCENT = 0.01  # slip peaks below this count as no slip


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
    lines = [
        '| candidate | fitted on all six surfaces | in-sample accuracy (%) '
        '| leave-one-out accuracy (%) | aluminium, in / out (mm/s) |',
        '|---|---|---|---|---|',
    ]
    for r in reports:
        alu = SURFACES.index('anodized_aluminum')
        lines.append(
            f'| {r.candidate.label} | {_values_text(r.full.values)} | '
            f'{_range(r.in_sample_accuracy())} | {_range(r.loso_accuracy())} | '
            f'{r.model_mm_s[alu]:.1f} / {r.loso_mm_s["anodized_aluminum"]:.1f} |'
        )
    return lines


def _detail(r: CandidateReport) -> list[str]:
    in_acc, out_acc = r.in_sample_accuracy(), r.loso_accuracy()
    lines = [
        f'### {r.candidate.label}',
        '',
        f'Fitted on all six surfaces: {_values_text(r.full.values)} (cost {r.full.cost:.4f}).',
        '',
        '| surface | experiment (mm/s) | model, fitted (mm/s) | accuracy (%) '
        '| left out: predicted (mm/s) | accuracy (%) | parameters fitted without it |',
        '|---|---|---|---|---|---|---|',
    ]
    for s, v in zip(SURFACES, r.model_mm_s, strict=True):
        lines.append(
            f'| {s} | {TABLE_II_MM_S[s][EXP_V2]:.1f} | {v:.1f} | '
            f'{_f(in_acc.get(s, math.nan))} | {r.loso_mm_s[s]:.1f} | '
            f'{_f(out_acc.get(s, math.nan))} | {_values_text(r.loso[s].values)} |'
        )
    return [*lines, '']


def _speed_rows(title: str, speeds, scored: bool = True) -> list[str]:
    acc = accuracies(dict(zip(SURFACES, speeds, strict=True))) if scored else {}
    return [
        f'| {title} | '
        + ' | '.join(
            f'{v:.1f}' + (f' ({acc[s]:.1f} %)' if s in acc else '')
            for s, v in zip(SURFACES, speeds, strict=True)
        )
        + f' | {_range(acc) if acc else "-"} |'
    ]


def duration_changes(report: CandidateReport) -> tuple[np.ndarray, np.ndarray]:
    """A task: a fit's speeds (mm/s) over CHECK_DURATION_S, and along the initial x axis.

    Both as differences from the fitted path speeds of DURATION_S runs, per surface.
    """
    r = report
    change = SpeedModel(CHECK_DURATION_S).speeds(r.candidate, r.full.unit_x) - r.model_mm_s
    along_x = (
        np.array(
            [
                1000.0
                * forward_speed(
                    ModelParameters.load(ROBOT, s),
                    CRANK_HZ,
                    DURATION_S,
                    r.candidate.build(r.full.unit_x),
                )
                for s in SURFACES
            ]
        )
        - r.model_mm_s
    )
    return change, along_x


def _duration_check(reports: list[CandidateReport], changes) -> list[str]:
    lines = [
        f'| candidate | largest change of a fitted speed, {DURATION_S:g} s -> '
        f'{CHECK_DURATION_S:g} s (mm/s) | surface | largest difference, speed along the '
        f'initial x axis minus path speed, {DURATION_S:g} s (mm/s) | surface |',
        '|---|---|---|---|---|',
    ]
    for r, (change, along_x) in zip(reports, changes, strict=True):
        i, j = int(np.argmax(np.abs(change))), int(np.argmax(np.abs(along_x)))
        lines.append(
            f'| {r.candidate.label} | {change[i]:+.2f} | {SURFACES[i]} | '
            f'{along_x[j]:+.2f} | {SURFACES[j]} |'
        )
    return lines


def _tracking_section(rows: list[dict], split: tuple) -> list[str]:
    out = [
        '## Section 7.2 tracking errors beside the model with a 45/55 mass split',
        '',
        'The paper gives, for V2 on carpet, the mean and standard deviation of the '
        'position and velocity tracking errors between its simulation and its optical '
        'tracker (Figs. 7, 8), the slip peaks and the peak module speeds, and says the '
        "measured difference between the modules' slip was reproduced with 45 % of the "
        'mass on the front (electronics) module. We do not have its measured '
        'trajectories, so the tracking errors themselves cannot be recomputed: a '
        'tracking error needs the measured curve sample by sample, and the paper does not '
        'say over which window, over which module(s), or in which sign (simulation minus '
        'experiment is assumed here). What can be compared is below.',
        '',
    ]
    out += [
        '| quantity | 2 Hz: model, equal masses | 2 Hz: model, 45/55 | 2 Hz: paper '
        '| 6 Hz: model, equal masses | 6 Hz: model, 45/55 | 6 Hz: paper |',
        '|---|---|---|---|---|---|---|',
    ]

    def line(name, even, split, paper):
        cells = []
        for r in rows:
            cells += [even(r), split(r), paper(r)]
        out.append(f'| {name} | ' + ' | '.join(cells) + ' |')

    line(
        'average forward velocity (mm/s)',
        lambda r: _f(r['speed_even_mm_s']),
        lambda r: _f(r['speed_split_mm_s']),
        lambda r: (
            f'{TABLE_II_MM_S["carpet"][EXP_V2]:.1f} (Table II exp.)'
            if r['crank_hz'] == CRANK_HZ
            else 'not given'
        ),
    )
    line(
        'peak module speed (mm/s)',
        lambda r: _f(r['peak_even_mm_s'], 0),
        lambda r: _f(r['peak_split_mm_s'], 0),
        lambda r: f'{PAPER_PEAK_SPEED_MM_S[r["crank_hz"]]:.0f}',
    )
    line(
        'electronics slip peak (% of forward peak)',
        lambda r: _f(r['slip_even'][0], 2),
        lambda r: _f(r['slip_split'][0], 2),
        lambda r: f'{PAPER_SLIP_PERCENT[r["crank_hz"]][0]:g}',
    )
    line(
        'motor slip peak (% of forward peak)',
        lambda r: _f(r['slip_even'][1], 2),
        lambda r: _f(r['slip_split'][1], 2),
        lambda r: f'{PAPER_SLIP_PERCENT[r["crank_hz"]][1]:g}',
    )
    out += [
        '',
        f'How far the mass split alone moves the model (45/55 minus equal masses, '
        f"both modules, first {TRACKING_WINDOW_S:g} s from rest), beside the paper's "
        'tracking errors (its simulation minus its measurement):',
        '',
        '| crank (Hz) | position, 45/55 minus equal (mm) | paper position error (mm) '
        '| velocity, 45/55 minus equal (mm/s) | paper velocity error (mm/s) |',
        '|---|---|---|---|---|',
    ]
    for r in rows:
        (pm, ps), (vm, vs) = r['split_vs_even']
        paper = r['paper']
        out.append(
            f'| {r["crank_hz"]:g} | {pm:+.1f} +/- {ps:.1f} | '
            f'{paper["position_mm"][0]:+.1f} +/- {paper["position_mm"][1]:.1f} | '
            f'{vm:+.1f} +/- {vs:.1f} | {paper["velocity_mm_s"][0]:+.1f} +/- '
            f'{paper["velocity_mm_s"][1]:.1f} |'
        )
    out += ['', "Readings of the paper's figures that the model supports or rules out:", '']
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
            + (
                'That is about the length of the figure, so the three numbers are consistent '
                'with a run that started offset from the simulation and then drifted; '
                if window <= 1.5 * TRACKING_WINDOW_S
                else 'That is longer than the figure, so the error is mostly a constant offset, '
                'not a drift; '
            )
            + (
                f'the mean velocity error is {abs(v_mean) / abs(split_change):.0f} times the '
                f"{split_change:+.1f} mm/s by which the 45/55 split changes the model's "
                'speed, so the split does not account for it.'
                if abs(split_change) >= 0.05
                else "the 45/55 split does not change the model's speed here, so it cannot "
                'account for it.'
            )
        )
        if math.isfinite(r['shift_s']):
            out.append(
                f'- {hz:g} Hz: a pure timing mismatch of {1000 * r["shift_s"]:.1f} ms '
                f'({100 * r["shift_s"] * hz:.0f} % of the {period_ms:.0f} ms cycle) between '
                f"two copies of the 45/55 model gives the paper's velocity spread "
                f'{v_std:.1f} mm/s; the same mismatch gives a position spread of only '
                f'{r["shift_position_spread_mm"]:.1f} mm (paper: {p_std:.1f} mm). The '
                'velocity spread is what a small phase error produces; the position spread '
                'needs a drift, not a phase error. Neither is evidence about friction.'
            )
        else:
            out.append(
                f'- {hz:g} Hz: no timing mismatch up to half a cycle reaches the '
                f"paper's velocity spread of {v_std:.1f} mm/s in the 45/55 model."
            )
        (e_split, m_split), (e_even, m_even) = r['slip_split'], r['slip_even']
        paper_e, paper_m = PAPER_SLIP_PERCENT[hz]
        if max(e_split, m_split, e_even, m_even) < SLIP_FLOOR_PERCENT:
            out.append(
                f'- {hz:g} Hz: neither module slips back in the model, with either '
                f'mass split (paper: electronics {paper_e:g} %, motor {paper_m:g} %); '
                f"the model's peak module speed is {r['peak_split_mm_s']:.0f} mm/s "
                f"against the paper's {PAPER_PEAK_SPEED_MM_S[hz]:.0f} mm/s, so at "
                "this frequency the model's stroke is gentler than the prototype's."
            )
        else:
            more = 'more' if e_split > m_split else 'less'
            out.append(
                f"- {hz:g} Hz: with 45/55 the model's electronics module slips {more} "
                f'than the motor module ({e_split:.2f} % vs {m_split:.2f} %; paper '
                f'{paper_e:g} % vs {paper_m:g} %; equal masses {e_even:.2f} % vs '
                f'{m_even:.2f} %).'
            )
    fraction, (e_fit, m_fit) = split
    e_paper, m_paper = PAPER_SLIP_PERCENT[CRANK_HZ]
    six = next(r for r in rows if r['crank_hz'] == CRANK_HZ)
    out.append(
        f'- {CRANK_HZ:g} Hz: the front mass fraction whose slip peaks best match the '
        f"paper's ({e_paper:g} %, {m_paper:g} %) in this model is {fraction:.3f}, "
        f'giving {e_fit:.2f} % and {m_fit:.2f} %; with {MASS_SPLIT_PAPER:.2f} the motor '
        f"module's slip goes from {six['slip_even'][1]:.2f} % to "
        f"{six['slip_split'][1]:.2f} % and the electronics module's from "
        f'{six["slip_even"][0]:.2f} % to {six["slip_split"][0]:.2f} %.'
    )
    out += [
        '',
        'Cannot be compared without the measured trajectories: the tracking errors '
        'themselves, the phase of the slips within each stroke, and whether the 45/55 '
        "split (found on the paper's model, with its friction reading) is the one this "
        'model needs; the slip peaks above are the only measured quantities that bear on '
        'the mass split, and they are single figures without a spread.',
    ]
    return out


def build_report(batch=None, progress=None) -> str:
    """The markdown page: fits of every effect against Table II's experimental V2 column.

    batch: where the fits, checks and tracking runs go (default: here, in turn).
    """
    model = SpeedModel()
    base = model.base()
    base_along_x = np.array(
        [1000.0 * forward_speed(model.params[s], CRANK_HZ, DURATION_S) for s in SURFACES]
    )
    singles, pairs = evaluate_catalogue(batch, progress)
    batch = batch or SerialBatch()
    changes = batch.map(duration_changes, singles + pairs, chunk=1)
    *tracking_rows, split = batch.map(
        tracking_task,
        [('compare', hz) for hz in sorted(PAPER_TRACKING)] + [('split', CRANK_HZ)],
        chunk=1,
    )
    paper_v2, paper_v1 = paper_accuracy(SIM_V2, EXP_V2), paper_accuracy(SIM_V1, EXP_V1)
    both = list(paper_v2.values()) + list(paper_v1.values())
    floor = zero_speed_scale_mm_s()
    out = [
        "# Catalogue effects against the paper's measured speeds",
        '',
        'Generated by `ros2 run mmir_sim paper_effects --out docs/effects_vs_paper.md` '
        "from the model and the paper's Table II; do not edit by hand.",
        '',
        f"Target: Table II's experimental V2 column (6 Hz). Model: MMIR V2 at "
        f"{CRANK_HZ:g} Hz, average speed along the path of the modules' midpoint over "
        f'whole crank turns after 1 s of a {DURATION_S:g} s run from rest (for a straight '
        "run the paper's average forward velocity: on the base model it differs from "
        "paper_check's speed along the forward axis by at most "
        f'{np.max(np.abs(base - base_along_x)):.2f} mm/s). The base model is the reading '
        "of the friction law that best matches the paper's simulated column "
        '(docs/model_vs_paper.md). '
        'Each candidate has one parameter set for all six surfaces, fitted by bounded '
        'least squares on relative errors (model - experiment) / experiment, started from '
        'the best point of a grid over the parameter bounds; on aluminium, where the '
        f'robot did not move, the error is measured against {floor:.1f} mm/s, the slowest '
        'speed of a surface where it did. Accuracy is 100 - |error| % as the paper '
        'scores its model (undefined on aluminium, whose speed is listed in mm/s). '
        'Leave-one-surface-out (LOSO): fit on five surfaces, predict the sixth; the '
        "paper's model was not fitted to these measurements, so LOSO is the fair "
        'comparison with its accuracy.',
        '',
        "## The paper's own accuracy (Table II, simulated vs experimental)",
        '',
        '| surface | V2 sim | V2 exp | V2 accuracy (%) | V1 sim | V1 exp | V1 accuracy (%) |',
        '|---|---|---|---|---|---|---|',
    ]
    for s in SURFACES:
        sim1, sim2, exp1, exp2 = TABLE_II_MM_S[s]
        out.append(
            f'| {s} | {sim2:.1f} | {exp2:.1f} | {_f(paper_v2.get(s, math.nan))} | '
            f'{sim1:.1f} | {exp1:.1f} | {_f(paper_v1.get(s, math.nan))} |'
        )
    out += [
        '',
        f'V2: {_range(paper_v2)} %; V1: {_range(paper_v1)} %; both robots '
        f'{min(both):.1f}-{max(both):.1f} %, the paper\'s "73-98.5 %" (its lower bound is '
        'V1 on floor tiles; V2 alone does no worse than '
        f'{worst(paper_v2):.1f} %).',
        '',
        '## Base model and the fitted candidates (V2, 6 Hz, mm/s, accuracy in brackets)',
        '',
        '| model | ' + ' | '.join(SURFACES) + ' | accuracy (%) |',
        '|---|' + '---|' * (len(SURFACES) + 1),
    ]
    out += _speed_rows('experiment (Table II)', experimental_mm_s(), scored=False)
    out += _speed_rows("paper's simulation", [TABLE_II_MM_S[s][SIM_V2] for s in SURFACES])
    out += _speed_rows('base model', base)
    for r in singles + pairs:
        out += _speed_rows(f'{r.candidate.label}, fitted', r.model_mm_s)
    out += [
        '',
        '## Ranking (best worst-case leave-one-out accuracy first)',
        '',
        '### Single effects',
        '',
        *_summary_table(singles),
        '',
        f'### Pairs of the {PAIR_COUNT} single effects with the lowest in-sample cost',
        '',
        *_summary_table(pairs),
        '',
    ]
    out += _verdict(base, singles, pairs, paper_v2)
    out += ['', '## Per candidate: fitted speeds and leave-one-surface-out predictions', '']
    for r in singles + pairs:
        out += _detail(r)
    out += [
        '## Run length check',
        '',
        f'Fits use {DURATION_S:g} s runs; the fitted parameter sets rerun for '
        f'{CHECK_DURATION_S:g} s (friction_drift depends on the run length by nature: the '
        'coefficients keep changing). The last columns show why the fits use the path '
        'speed rather than the distance along the initial forward axis: an effect that '
        'makes the robot curve (servo_misalignment) lowers the latter more the longer the '
        'run, which a fit would otherwise exploit.',
        '',
        *_duration_check(singles + pairs, changes),
        '',
    ]
    out += _tracking_section(tracking_rows, split)
    out += ['', f'Model runs for the fits: {sum(r.runs for r in singles + pairs)}.']
    return '\n'.join(out) + '\n'


def _verdict(base, singles, pairs, paper_v2) -> list[str]:
    base_acc = accuracies(dict(zip(SURFACES, base, strict=True)))
    everything = singles + pairs
    best_in = min(everything, key=lambda r: r.full.cost)
    best_out = max(everything, key=lambda r: worst(r.loso_accuracy()))
    base_cost = 0.5 * float(np.sum(relative_errors(base) ** 2))
    helpful = [r for r in singles if r.full.cost < 0.9 * base_cost]
    beats = [r for r in everything if worst(r.loso_accuracy()) > worst(paper_v2)]
    base_mean = float(np.mean(list(base_acc.values())))
    above_base = [r for r in everything if np.mean(list(r.loso_accuracy().values())) > base_mean]
    mean_beats = [
        r
        for r in everything
        if np.mean(list(r.loso_accuracy().values())) > np.mean(list(paper_v2.values()))
    ]
    lines = [
        '## Verdict',
        '',
        f'- Base model against the experiment: {_range(base_acc)} % (cost '
        f"{base_cost:.4f}); the paper's own V2 simulation: {_range(paper_v2)} %.",
        f'- Best in-sample fit: {best_in.candidate.label} '
        f'({_values_text(best_in.full.values)}), '
        f'{_range(best_in.in_sample_accuracy())} %, cost {best_in.full.cost:.4f}.',
        f'- Best out of sample (worst LOSO accuracy): {best_out.candidate.label}, LOSO '
        f'{_range(best_out.loso_accuracy())} %.',
        '- Single effects that lower the in-sample cost by more than 10 % from the base '
        'model: '
        + (', '.join(f'{r.candidate.label} ({r.full.cost:.4f})' for r in helpful) or 'none')
        + '.',
        "- Candidates whose worst LOSO accuracy beats the paper's worst V2 accuracy "
        f'({worst(paper_v2):.1f} %): '
        + (
            ', '.join(f'{r.candidate.label} ({worst(r.loso_accuracy()):.1f} %)' for r in beats)
            or 'none'
        )
        + '.',
        "- Candidates whose mean LOSO accuracy beats the paper's mean V2 accuracy "
        f'({np.mean(list(paper_v2.values())):.1f} %): '
        + (
            ', '.join(
                f'{r.candidate.label} ({np.mean(list(r.loso_accuracy().values())):.1f} %)'
                for r in mean_beats
            )
            or 'none'
        )
        + '.',
        '- Candidates whose mean LOSO accuracy beats the base model with no effect '
        f'({base_mean:.1f} %, nothing fitted): '
        + (
            ', '.join(
                f'{r.candidate.label} ({np.mean(list(r.loso_accuracy().values())):.1f} %)'
                for r in above_base
            )
            or 'none'
        )
        + '.',
        '- Caveats: six numbers, each the mean of 10 trials whose spread the paper does '
        'not give, with friction coefficients whose own standard deviations (Table I) '
        'move the model by more than some of these gaps; a one-parameter effect fitted '
        'to five numbers can still be a proxy for per-surface friction error rather '
        'than the physics its name says. Parameters that swing between LOSO folds '
        '(per-candidate tables) are not identified by these data.',
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    """Write the page (or print it); progress on stderr."""
    parser = argparse.ArgumentParser(prog='paper_effects', description=__doc__.split('\n')[0])
    parser.add_argument('--out', help='markdown file to write (default: print)')
    add_batch_options(parser)
    args = parser.parse_args(argv)
    progress = Progress('paper_effects')
    try:
        with batch_from_args(args) as batch:
            report = build_report(batch, progress)
    except ValueError as error:
        print(f'paper_effects: error: {error}', file=sys.stderr)
        return 2
    write_page(report, args.out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
