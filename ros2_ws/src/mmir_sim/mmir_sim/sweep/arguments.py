"""The command-line options of mmir-model sweep (argparse only, nothing heavy)."""

from __future__ import annotations

from ..batch.options import add_batch_options


def add_sweep_parser(commands, add_model_options) -> None:
    """Register the sweep subcommand on mmir-model's subparsers."""
    text = 'simulate every combination of model, effect and command values (design study)'
    sub = commands.add_parser('sweep', help=text, description=text)
    sub.add_argument('--robot', default='mmir_v2', help='robot name in mmir_description')
    sub.add_argument(
        '--vary',
        action='append',
        required=True,
        metavar='NAME=VALUES',
        help='a parameter and its values: START:STOP:STEP (stop included) or '
        'A,B,C; NAME is crank_hz, theta_deg, a model parameter '
        '(coupler_length_m, stroke_m, mu_F, ...) or EFFECT.PARAM '
        '(switches the effect on); repeatable, every combination is run',
    )
    sub.add_argument(
        '--surface',
        nargs='+',
        action='extend',
        metavar='S',
        help='surfaces (default carpet); several are one more axis',
    )
    sub.add_argument(
        '--crank-hz',
        type=float,
        default=6.0,
        help='crank frequency where crank_hz is not varied (Hz)',
    )
    sub.add_argument(
        '--theta-deg',
        type=float,
        default=0.0,
        help='relative angle where theta_deg is not varied (deg, + turns left)',
    )
    sub.add_argument(
        '--duration', type=float, default=10.0, help='simulated time of each run, from rest (s)'
    )
    sub.add_argument(
        '--out',
        required=True,
        metavar='DIR',
        help='folder for sweep.csv (and sweep.parquet), the plots and index.html',
    )
    sub.add_argument('--quiet', action='store_true', help='no progress messages')
    add_model_options(sub)
    add_batch_options(sub)
