"""The model-versus-measurement subcommands of mmir-model: compare, diagnose, fit, report."""

from __future__ import annotations

import argparse
import json
import sys

from ..model.effects import effect_names, load_effect_file
from .compare import compare
from .diagnose import diagnose
from .fitting import fit_named, score, split_run
from .runs import load_run


def add_parsers(commands, add_model_options) -> None:
    """Register the subcommands on mmir-model's subparsers."""
    for name, text in (('compare', 'compare the model with a measured run'),
                       ('diagnose', 'find which physical effect the model is missing'),
                       ('fit', 'fit named effects to a run and show the error ladder'),
                       ('report', 'write plots and an HTML page for a run')):
        sub = commands.add_parser(name, help=text, description=text)
        sub.add_argument('data', help='run: mmir-trajectory-v1 CSV or rosbag2 bag')
        sub.add_argument('--robot', help="robot name, if the run's metadata lacks it")
        sub.add_argument('--surface', help="surface name, if the run's metadata lacks it")
        sub.add_argument('--json', metavar='OUT.json', help='write the results as JSON')
        sub.add_argument('--quiet', action='store_true', help='no progress messages')
        if name in ('compare', 'fit'):
            add_model_options(sub)
        else:
            sub.add_argument('--effect-file', action='append', default=[], metavar='FILE.py',
                             help='add the effects defined in a Python file to the candidates')
            sub.add_argument('--candidates', metavar='A,B,...',
                             help='comma-separated effects to try (default: all)')
        if name == 'report':
            sub.add_argument('--out', required=True, metavar='DIR',
                             help='folder for index.html and the PNG plots')


def _progress(args):
    if getattr(args, 'quiet', False):
        return None
    return lambda message: print(f'[{args.command}] {message}', file=sys.stderr, flush=True)


def _write_json(path: str | None, data: dict) -> None:
    if path:
        with open(path, 'w', encoding='utf-8') as stream:
            json.dump(data, stream, indent=1)
        print(f'wrote {path}')


def _candidates(args) -> list[str]:
    added = []
    for path in args.effect_file:
        added += load_effect_file(path)
    if args.candidates:
        names = [n.strip() for n in args.candidates.split(',') if n.strip()]
        known = set(effect_names())
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ValueError(f'unknown candidate effect(s) {", ".join(unknown)} '
                             f'(known: {", ".join(sorted(known))})')
        return names
    return effect_names()


def run_compare(args, effects_from_args) -> int:
    """mmir-model compare."""
    run = load_run(args.data, args.robot, args.surface)
    effects = effects_from_args(args)
    result = compare(run, run.params, effects)
    print('\n'.join(result.summary_lines()))
    _write_json(args.json, {
        'run': run.source, 'effects': [repr(e) for e in effects],
        'rmse_position_m': result.rmse_position_m,
        'rmse_position_electronics_m': result.module_rmse_m(0),
        'rmse_position_motor_m': result.module_rmse_m(1),
        'heading_rmse_rad': result.heading_rmse_rad,
        'measured_speed_m_s': result.measured_speed_m_s,
        'model_speed_m_s': result.model_speed_m_s,
        'speed_error_percent': result.speed_error_percent,
        'cycle_displacement_m': result.cycle_displacement_m.tolist(),
        'noise_m': run.noise_m})
    return 0


def run_diagnose(args) -> int:
    """mmir-model diagnose."""
    run = load_run(args.data, args.robot, args.surface)
    result = diagnose(run, _candidates(args), progress=_progress(args))
    print('\n'.join(result.summary_lines()))
    print('ranking (held-out position RMSE):')
    for c in result.ranking:
        print(f'  {c.effect:20s} {c.score.heldout_rmse_m * 1000:7.2f} mm  delta BIC '
              f'{c.delta_bic:+9.0f}  {"accepted" if c.accepted else ""}')
    print('ladder: ' + ' -> '.join(
        f'{"+".join(e.name for e in s.effects) or "base"} {s.heldout_rmse_m * 1000:.2f} mm'
        for s in result.ladder))
    print(f'{result.model_runs} model runs in {result.seconds:.1f} s')
    _write_json(args.json, result.as_dict())
    return 0


def run_fit(args, effects_from_args) -> int:
    """mmir-model fit: the named effects fitted in order, with the ladder."""
    run = load_run(args.data, args.robot, args.surface)
    names = [e.name for e in effects_from_args(args)]
    if not names:
        raise ValueError('fit needs at least one --effect NAME')
    split = split_run(run)
    baseline = score(split, run.params, [])
    steps, runs = fit_named(split, run.params, names, progress=_progress(args))
    print(f'baseline: held-out {baseline.heldout_rmse_m * 1000:.2f} mm, fitted windows '
          f'{baseline.fit_rmse_m * 1000:.2f} mm')
    for step in steps:
        effect = step.effects[-1]
        values = ', '.join(f'{k}={v:.4g}' for k, v in effect.values.items())
        print(f'+ {effect.name} ({values}): held-out {step.heldout_rmse_m * 1000:.2f} mm, '
              f'fitted windows {step.fit_rmse_m * 1000:.2f} mm')
    print(f'{runs + 1} model runs')
    _write_json(args.json, {
        'run': run.source,
        'ladder': [{'effects': [e.name for e in s.effects],
                    'params': {e.name: dict(e.values) for e in s.effects},
                    'heldout_rmse_position_m': s.heldout_rmse_m} for s in [baseline, *steps]]})
    return 0


def run_report(args) -> int:
    """mmir-model report."""
    from .report import write_report

    run = load_run(args.data, args.robot, args.surface)
    result = diagnose(run, _candidates(args), progress=_progress(args))
    page = write_report(result, args.out)
    print('\n'.join(result.summary_lines()))
    print(f'report: {page}')
    _write_json(args.json, result.as_dict())
    return 0


def dispatch(args: argparse.Namespace, effects_from_args) -> int:
    """Run the analysis subcommand named in args.command."""
    if args.command == 'compare':
        return run_compare(args, effects_from_args)
    if args.command == 'diagnose':
        return run_diagnose(args)
    if args.command == 'fit':
        return run_fit(args, effects_from_args)
    return run_report(args)
