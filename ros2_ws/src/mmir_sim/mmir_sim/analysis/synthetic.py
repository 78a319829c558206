r"""Synthetic measured runs: the model with a hidden effect, sampled like a tracker.

    ros2 run mmir_sim make_synthetic_run --surface carpet --effect mass_split \\
        --param front_fraction=0.45 --out run.csv

writes an mmir-trajectory-v1 CSV whose header carries only the nominal
parameters, the effect hidden in the motion, with Gaussian tracking noise
(default 0.5 mm on x, y and 0.005 rad on phi, as the dev set's tracker).
The commanded relative angle ramps in over the first 0.15 s.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..model import (
    CommandSchedule,
    ModelParameters,
    Trajectory,
    create_effect,
    simulate,
    write_trajectory_csv,
)
from ..model.effects import load_effect_file, parse_assignments
from ..model.simulate import DEFAULT_STEPS_PER_SAMPLE
from ..model.trajectory import add_tracking_noise

THETA_RAMP_S = 0.15


def synthetic_run(
    robot: str,
    surface: str,
    crank_hz: float,
    theta_rad: float,
    duration_s: float,
    effects=(),
    noise_m: float = 0.0005,
    noise_rad: float = 0.005,
    seed: int = 0,
    steps_per_sample: int = DEFAULT_STEPS_PER_SAMPLE,
) -> Trajectory:
    """A noisy 200 Hz trajectory of the model with the given (hidden) effects.

    steps_per_sample sets the integrator step (1 / (200 Hz steps_per_sample));
    a step other than the analysis' own makes data and model differ as a
    measurement and a model do, not bit for bit.
    """
    params = ModelParameters.load(robot, surface)
    params.max_theta_rad = max(params.max_theta_rad, abs(theta_rad))
    ramp = np.linspace(0.0, THETA_RAMP_S, 16)
    times = np.concatenate([ramp, [duration_s + 1.0]])
    thetas = np.concatenate(
        [theta_rad * 0.5 * (1 - np.cos(np.pi * ramp / THETA_RAMP_S)), [theta_rad]]
    )
    schedule = CommandSchedule(times, np.full(times.size, crank_hz), thetas)
    run = simulate(
        params, schedule, duration_s, effects=list(effects), steps_per_sample=steps_per_sample
    )
    nominal = ModelParameters.load(robot, surface)
    trajectory = run.to_trajectory(
        metadata={'mass1_kg': f'{nominal.mass1_kg:.6g}', 'mass2_kg': f'{nominal.mass2_kg:.6g}'}
    )
    add_tracking_noise(trajectory, noise_m, noise_rad, seed)
    return trajectory


def main(argv: list[str] | None = None) -> int:
    """Write a synthetic measured run."""
    parser = argparse.ArgumentParser(prog='make_synthetic_run', description=__doc__.split('\n')[0])
    parser.add_argument('--robot', default='mmir_v2')
    parser.add_argument('--surface', default='carpet')
    parser.add_argument('--crank-hz', type=float, default=6.0)
    parser.add_argument('--theta-deg', type=float, default=0.0)
    parser.add_argument('--duration', type=float, default=12.0, help='s')
    parser.add_argument('--effect', action='append', default=[], help='hidden effect')
    parser.add_argument(
        '--effect-file',
        action='append',
        default=[],
        metavar='FILE.py',
        help='load effects defined in a Python file (repeatable)',
    )
    parser.add_argument('--param', action='append', default=[], help='[EFFECT.]NAME=VALUE')
    parser.add_argument('--noise-m', type=float, default=0.0005)
    parser.add_argument('--noise-rad', type=float, default=0.005)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument(
        '--steps-per-sample',
        type=int,
        default=DEFAULT_STEPS_PER_SAMPLE,
        help='integrator steps per 200 Hz sample',
    )
    parser.add_argument('--out', required=True)
    args = parser.parse_args(argv)
    try:
        for path in args.effect_file:
            load_effect_file(path)
        values = parse_assignments(args.param, args.effect)
        effects = [create_effect(name, **values[name]) for name in args.effect]
        trajectory = synthetic_run(
            args.robot,
            args.surface,
            args.crank_hz,
            math.radians(args.theta_deg),
            args.duration,
            effects,
            args.noise_m,
            args.noise_rad,
            args.seed,
            args.steps_per_sample,
        )
        write_trajectory_csv(trajectory, args.out)
    except (ValueError, OSError) as error:
        print(f'make_synthetic_run: error: {error}', file=sys.stderr)
        return 2
    print(
        f'wrote {args.out}: {len(trajectory)} samples, hidden: '
        f'{", ".join(map(repr, effects)) or "nothing"}'
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
