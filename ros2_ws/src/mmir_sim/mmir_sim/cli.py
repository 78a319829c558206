r"""mmir-model: the dynamic model from the command line.

    mmir-model simulate --robot mmir_v2 --surface carpet --crank-hz 6 \\
        --theta-deg 0 --duration 10 --out run.csv

writes the model's trajectory as mmir-trajectory-v1; compare, diagnose, fit
and report set the model against a measured run; curves writes (or checks) a
robot's command curve table for mmir_description. Every error is one line on
stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from mmir_description.params import ParameterError, surface_names
from mmir_robot.curves import CommandCurves, CurvesError, curves_text, read_curves_file

from .analysis import commands as analysis
from .analysis.runs import RunError
from .model import (
    CommandError,
    CommandSchedule,
    EffectError,
    ModelParameters,
    TrajectoryError,
    average_forward_velocity,
    command_curves,
    simulate,
    write_trajectory_csv,
)
from .model.effects import create_effect, effect_names, load_effect_file, parse_assignments
from .model.gait_map import HOW
from .model.trajectory import add_tracking_noise

EXPECTED_ERRORS = (ParameterError, CommandError, EffectError, TrajectoryError, RunError,
                   CurvesError, ValueError, OSError)
MAX_SAMPLES = 1_000_000  # rows simulate writes at most (about 90 MB of CSV)
MAX_STEPS = 50_000_000  # integrator steps a run may take (about a minute on one core)
CURVES_RTOL = 1e-3  # --check: a table value may differ from the model's by this fraction...
CURVES_ATOL = 1e-6  # ... plus this (m/s, rad/s): rounding and floating-point noise, not a change


def _add_model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--effect', action='append', default=[], metavar='NAME',
                        help='switch on an effect (repeatable); see "mmir-model effects"')
    parser.add_argument('--param', action='append', default=[], metavar='[EFFECT.]NAME=VALUE',
                        help="set an effect's parameter (repeatable)")
    parser.add_argument('--effect-file', action='append', default=[], metavar='FILE.py',
                        help='load effects defined in a Python file (repeatable)')


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of mmir-model."""
    parser = argparse.ArgumentParser(prog='mmir-model', description=__doc__.split('\n')[0])
    commands = parser.add_subparsers(dest='command', required=True)

    sim = commands.add_parser('simulate', help='simulate a run and write it as CSV')
    sim.add_argument('--robot', default='mmir_v2', help='robot name in mmir_description')
    sim.add_argument('--surface', default='carpet', help='surface name (Table I)')
    sim.add_argument('--crank-hz', type=float, default=6.0, help='crank frequency (Hz)')
    sim.add_argument('--theta-deg', type=float, default=0.0,
                     help='relative angle between the modules (deg, positive turns left)')
    sim.add_argument('--commands', metavar='CSV',
                     help='time-varying commands: a CSV with columns t, crank_hz, theta_cmd '
                          '(s, Hz, rad), such as a trajectory file; replaces --crank-hz and '
                          '--theta-deg')
    sim.add_argument('--duration', type=float, default=10.0, help='simulated time (s)')
    sim.add_argument('--out', required=True, help='output CSV (mmir-trajectory-v1)')
    sim.add_argument('--sample-hz', type=float, default=200.0, help='output rate (Hz)')
    sim.add_argument('--steps-per-sample', type=int, default=4,
                     help='integrator steps per output sample')
    sim.add_argument('--noise-m', type=float, default=0.0,
                     help='standard deviation of tracking noise added to x, y (m)')
    sim.add_argument('--noise-rad', type=float, default=None,
                     help='tracking noise on phi (rad); default noise-m / 0.1 m')
    sim.add_argument('--seed', type=int, default=0, help='seed of the tracking noise')
    _add_model_options(sim)

    listing = commands.add_parser('effects', help='list the effects and their parameters')
    listing.add_argument('--effect-file', action='append', default=[], metavar='FILE.py',
                         help="list this file's effects instead of the catalogue (repeatable)")

    curves = commands.add_parser(
        'curves', help="a robot's command curves (speed; yaw rate) on each surface, as the "
        "table mmir_description ships (config/command_curves/ROBOT.yaml)")
    curves.add_argument('--robot', default='mmir_v2', help='robot name in mmir_description')
    curves.add_argument('--surface', action='append', default=[], metavar='NAME',
                        help='only this surface (repeatable; default: every surface)')
    target = curves.add_mutually_exclusive_group(required=True)
    target.add_argument('--out', metavar='FILE', help='write the table')
    target.add_argument('--check', metavar='FILE',
                        help="exit 1 if FILE's numbers differ from the model's by more than "
                             f'{CURVES_RTOL:g} relative + {CURVES_ATOL:g}')
    analysis.add_parsers(commands, _add_model_options)
    return parser


def effects_from_args(args: argparse.Namespace) -> list:
    """The effects named on the command line, with their parameter values."""
    for path in args.effect_file:
        load_effect_file(path)
    values = parse_assignments(args.param, args.effect)
    return [create_effect(name, **values[name]) for name in args.effect]


def _finite(name: str, value: float, minimum: float = 0.0) -> float:
    if not math.isfinite(value) or value < minimum:
        raise ValueError(f'{name} must be finite and >= {minimum:g}, got {value}')
    return value


def check_run_size(duration_s: float, sample_hz: float, steps_per_sample: int) -> None:
    """ValueError unless the run's output and work stay within MAX_SAMPLES and MAX_STEPS."""
    _finite('--duration', duration_s)
    if not (math.isfinite(sample_hz) and sample_hz > 0.0):
        raise ValueError(f'--sample-hz must be finite and > 0, got {sample_hz}')
    if steps_per_sample < 1:
        raise ValueError(f'--steps-per-sample must be >= 1, got {steps_per_sample}')
    samples = duration_s * sample_hz + 1.0
    if samples > MAX_SAMPLES:
        raise ValueError(f'--duration {duration_s:g} s at --sample-hz {sample_hz:g} is '
                         f'{samples:,.0f} samples, more than the {MAX_SAMPLES:,} simulate '
                         'writes: shorten the run or lower --sample-hz')
    steps = samples * steps_per_sample
    if steps > MAX_STEPS:
        raise ValueError(f'{samples:,.0f} samples x --steps-per-sample {steps_per_sample} is '
                         f'{steps:,.0f} integrator steps, more than the {MAX_STEPS:,} allowed: '
                         'lower --steps-per-sample or --sample-hz')


def run_simulate(args: argparse.Namespace) -> int:
    """The simulate subcommand."""
    check_run_size(args.duration, args.sample_hz, args.steps_per_sample)
    params = ModelParameters.load(args.robot, args.surface)
    if args.commands:
        schedule = CommandSchedule.from_csv(args.commands)
    else:
        schedule = CommandSchedule.constant(_finite('--crank-hz', args.crank_hz),
                                            math.radians(_finite('--theta-deg', args.theta_deg,
                                                                 -math.inf)))
    effects = effects_from_args(args)
    run = simulate(params, schedule, args.duration, effects=effects,
                   sample_hz=args.sample_hz, steps_per_sample=args.steps_per_sample)
    trajectory = run.to_trajectory()
    noise_m = _finite('--noise-m', args.noise_m)
    if noise_m > 0.0 or args.noise_rad:
        noise_rad = noise_m / 0.1 if args.noise_rad is None else _finite('--noise-rad',
                                                                         args.noise_rad)
        add_tracking_noise(trajectory, noise_m, noise_rad, args.seed)
    write_trajectory_csv(trajectory, args.out)
    speed = average_forward_velocity(run.t, run.poses[:, 0], run.poses[:, 3],
                                     schedule.at(run.t)[0])
    slipping = np.mean(run.modes != 0, axis=0)
    print(f'{args.out}: {len(trajectory)} samples over {run.t[-1]:.2f} s, '
          f'{run.params.robot} on {run.params.surface}, effects: '
          f'{", ".join(map(repr, effects)) or "none"}')
    print(f'  electronics module moved {run.poses[-1, 0] - run.poses[0, 0]:+.4f} m in x, '
          f'{run.poses[-1, 1] - run.poses[0, 1]:+.4f} m in y, heading '
          f'{math.degrees(run.poses[-1, 2]):+.1f} deg')
    print(f'  average forward velocity {speed * 1000:.1f} mm/s; longitudinal slip share '
          f'electronics {slipping[0]:.0%}, motor {slipping[2]:.0%}')
    return 0


def run_effects(args: argparse.Namespace) -> int:
    """The effects subcommand: the catalogue, or the effects of the files given."""
    from .model.effects import effect_class
    from .model.hooks import hooked_functions

    names = [name for path in args.effect_file for name in load_effect_file(path)]
    for name in names or effect_names():
        cls = effect_class(name)
        functions = hooked_functions(cls)
        per_step = f' (per step: {", ".join(functions)})' if functions else ''
        print(f'{name}: {cls.summary}{per_step}')
        for p in cls.parameters:
            print(f'  {p.name} [{p.unit}] neutral {p.neutral:g}, bounds '
                  f'[{p.lower:g}, {p.upper:g}], one per {p.scope}: {p.description}')
    return 0


def _curves_difference(table: CommandCurves, model: CommandCurves) -> str | None:
    """The first value of table that differs from the model's beyond the tolerance, or None."""
    pairs = (('speed.crank_hz', table.speed.frequencies_hz, model.speed.frequencies_hz),
             ('speed.speed_m_s', table.speed.speeds_m_s, model.speed.speeds_m_s),
             ('turn.crank_hz', table.turn.frequencies_hz, model.turn.frequencies_hz),
             ('turn.theta_rad', table.turn.thetas_rad, model.turn.thetas_rad),
             ('turn.yaw_rate_left_rad_s', table.turn.left, model.turn.left),
             ('turn.yaw_rate_right_rad_s', table.turn.right, model.turn.right))
    for name, ours, theirs in pairs:
        if ours.shape != theirs.shape:
            return f'{name} has shape {ours.shape}, the model gives {theirs.shape}'
        bad = np.flatnonzero(np.abs(ours - theirs) > CURVES_ATOL + CURVES_RTOL * np.abs(theirs))
        if bad.size:
            k = int(bad[0])
            return (f'{name}[{k}] is {ours.ravel()[k]:.6g}, the model gives '
                    f'{theirs.ravel()[k]:.6g}')
    return None


def run_curves(args: argparse.Namespace) -> int:
    """The curves subcommand."""
    surfaces = args.surface or surface_names()
    computed = [command_curves(ModelParameters.load(args.robot, s)) for s in surfaces]
    if args.out:
        with open(args.out, 'w', encoding='utf-8') as stream:
            stream.write(curves_text(computed, HOW))
        print(f'{args.out}: command curves of {args.robot} on {", ".join(surfaces)}')
        return 0
    table = read_curves_file(args.check)
    for model in computed:
        ours = table.surfaces.get(model.surface)
        problem = ('missing' if ours is None else _curves_difference(ours, model))
        if problem:
            print(f'mmir-model: {args.check}: surfaces.{model.surface}: {problem}; regenerate '
                  f'with mmir-model curves --robot {args.robot} --out {args.check}',
                  file=sys.stderr)
            return 1
    print(f'{args.check}: matches the model on {", ".join(surfaces)}')
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of mmir-model."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == 'simulate':
            return run_simulate(args)
        if args.command == 'effects':
            return run_effects(args)
        if args.command == 'curves':
            return run_curves(args)
        return analysis.dispatch(args, effects_from_args)
    except EXPECTED_ERRORS as error:
        print(f'mmir-model: error: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
